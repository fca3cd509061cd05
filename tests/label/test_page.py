# SPDX-License-Identifier: GPL-3.0-or-later
"""The labeling page in headless Chromium, driven by synthetic pointer events
through the DevTools protocol (cdp.py): strokes reach the saved label file
on the faces under the brush, a reload keeps them, a run from the page gives
the labels of `coseg run --labeled` with that file, and bad requests from a
browser (no token, `..`, an oversized body, another origin) are refused while
the server goes on. Skips where Chromium is not installed."""
import filecmp
import json

import pytest

from cdp import Browser, find_chromium
from conftest import read_labels_txt, run_tool

pytestmark = pytest.mark.skipif(find_chromium() is None, reason="chromium is not installed (apt-get install chromium)")


def open_page(browser, server):
    page = browser.open(server.url)
    page.wait_for("document.body.dataset.state === 'ready'", timeout=60)
    return page


def show(page, shape):
    page.evaluate(f"cosegLabel.setCurrent({shape})")
    page.wait_for(f"cosegLabel.screenPoint({shape}, 0) !== null || cosegLabel.current === {shape}", timeout=30)


def visible_point(page, shape, faces, start=0):
    """A face of `shape` the big view shows, with its point on screen."""
    for f in range(start, faces, max(1, faces // 400)):
        p = page.evaluate(f"cosegLabel.screenPoint({shape}, {f})")
        if p is not None and p["visible"]:
            return f, p
    raise AssertionError(f"no face of shape {shape} is on screen")


def paint(page, point, part):
    page.click_selector(f'[data-part="{part}"]')
    x, y = point["x"], point["y"]
    page.drag([(x, y), (x + 2, y), (x + 3, y + 1)])
    page.evaluate("cosegLabel.whenSaved()")


def test_strokes_reach_the_label_file_and_a_reload_keeps_them(demo, tmp_path, server_factory):
    family, _ = demo
    out = tmp_path / "out"
    s = server_factory(family, out)
    s.json("PUT", "/api/parts", json.dumps({"parts": ["cup", "stem", "base"], "from": [-1, -1, -1]}))
    fam = s.json("GET", "/api/family")
    shape, faces = 1, fam["shapes"][1]["faces"]
    stem = fam["shapes"][shape]["id"]
    with Browser() as browser:
        page = open_page(browser, s)
        show(page, shape)
        face, point = visible_point(page, shape, faces)
        paint(page, point, 2)
        names, labels = read_labels_txt(out / "strokes" / f"{stem}_labels.txt", faces)
        assert names == ["cup", "stem", "base"]
        assert labels[face] == 2, "the face under the pointer is not painted"
        painted = [f for f, l in enumerate(labels) if l >= 0]
        assert all(labels[f] == 2 for f in painted)
        assert 0 < len(painted) < faces // 4, len(painted)
        # The other shapes got nothing.
        assert not any((out / "strokes" / f"{sh['id']}_labels.txt").exists() for sh in fam["shapes"] if sh["index"] != shape)
        assert page.evaluate(f"cosegLabel.faceColour({shape}, {face})") == fam["parts"][2]["color"]
        assert not page.errors(), page.errors()
        # A reload (a new tab, the same state) shows the same strokes.
        again = open_page(browser, s)
        show(again, shape)
        assert again.evaluate(f"cosegLabel.faceColour({shape}, {face})") == fam["parts"][2]["color"]
        assert s.json("GET", "/api/family")["shapes"][shape]["painted"] == len(painted)
        assert not again.errors(), again.errors()


def test_a_run_from_the_page_gives_the_labels_of_coseg_run_labeled(coseg_exe, demo, tmp_path, server_factory):
    family, truth = demo
    out = tmp_path / "out"
    s = server_factory(family, out)
    fam = s.json("GET", "/api/family")
    shape, faces = 0, fam["shapes"][0]["faces"]
    names, gt = read_labels_txt(truth / f"{fam['shapes'][0]['id']}_labels.txt", faces)
    s.json("PUT", "/api/parts", json.dumps({"parts": names, "from": [-1] * len(names)}))
    with Browser() as browser:
        page = open_page(browser, s)
        show(page, shape)
        # One stroke on a visible face of each true part, in that part.
        for part in range(len(names)):
            candidates = [f for f in range(faces) if gt[f] == part]
            for f in candidates[:: max(1, len(candidates) // 50)]:
                p = page.evaluate(f"cosegLabel.screenPoint({shape}, {f})")
                if p is not None and p["visible"]:
                    paint(page, p, part)
                    break
        _, strokes = read_labels_txt(out / "strokes" / f"{fam['shapes'][0]['id']}_labels.txt", faces)
        assert set(strokes) - {-1} == set(range(len(names))), "a part got no stroke"
        page.click_selector("#run")
        page.wait_for("['done', 'failed', 'cancelled'].includes(cosegLabel.runState)", timeout=300)
        run = s.json("GET", "/api/run")
        assert run["state"] == "done", run
        page.wait_for(f"cosegLabel.version >= {s.json('GET', '/api/state')['version']}", timeout=30)
        assert not page.errors(), page.errors()
    by_cli = tmp_path / "cli"
    run_tool(coseg_exe, "-q", "run", family, "--labeled", out / "strokes", "-o", by_cli)
    for sh in fam["shapes"]:
        assert filecmp.cmp(out / f"{sh['id']}.seg", by_cli / f"{sh['id']}.seg", shallow=False), sh["id"]


def test_bad_requests_from_a_browser_get_their_errors_and_the_server_goes_on(demo, tmp_path, server_factory):
    family, _ = demo
    s = server_factory(family, tmp_path / "out")
    with Browser() as browser:
        page = open_page(browser, s)
        token = f"{{headers: {{'X-Coseg-Token': '{s.token}'}}}}"
        # The browser folds '..' and '%2e%2e' segments itself; encoded slashes reach the server.
        statuses = page.evaluate(f"""(async () => {{
            const status = async (url, init) => (await fetch(url, init)).status;
            return {{
                noToken: await status('/api/family'),
                wrongToken: await status('/api/family', {{headers: {{'X-Coseg-Token': 'x'}}}}),
                dotDot: await status('/file/a%2f..%2f..%2fetc%2fpasswd', {token}),
                oversized: await status('/api/strokes/0', {{method: 'PUT', body: new Uint8Array((64 << 20) + 1),
                                                          headers: {{'X-Coseg-Token': '{s.token}'}}}}),
                after: await status('/api/state', {token}),
            }};
        }})()""")
        assert statuses == {"noToken": 403, "wrongToken": 403, "dotDot": 403, "oversized": 413, "after": 200}, statuses
        # A page of another origin cannot read the server's answers (no CORS), and the server refuses it.
        other = browser.open("data:text/html,<title>elsewhere</title>")
        got = other.evaluate(f"fetch('http://127.0.0.1:{s.port}/api/family?token={s.token}')"
                             ".then(r => 'read ' + r.status, e => 'blocked')")
        assert got == "blocked", got
        assert s.alive()
        page.wait_for("document.body.dataset.state === 'ready'", timeout=10)
