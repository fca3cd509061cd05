#!/usr/bin/env python3
# SPDX-License-Identifier: GPL-3.0-or-later
"""The README's picture of the labeling page at work (docs/label-page.png).

    label-screenshot.py COSEG OUT.png

Makes a demo family (`coseg demo`), serves it with `coseg label`, paints a
few strokes inside each true part of the first shape through synthetic
pointer events in headless Chromium and co-segments the family from the
page; then corrects a second shape the same way, runs again, and takes a
screenshot once the labels are shown.
"""
import json
import pathlib
import struct
import shutil
import subprocess
import sys
import tempfile

import numpy

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parent.parent / "tests" / "label"))
from cdp import Browser  # noqa: E402
from conftest import LabelServer, read_labels_txt  # noqa: E402


def paint_parts(page, server, made, shape, parts):
    """Three short strokes inside each true part of `shape`, through the page."""
    _, truth = read_labels_txt(made / f"{shape['id']}_labels.txt", shape["faces"])
    i = shape["index"]
    page.evaluate(f"cosegLabel.setCurrent({i})")
    page.wait_for(f"cosegLabel.current === {i}", timeout=60)
    inner = innermost_first(server, i, truth)
    for part in range(parts):
        page.click_selector(f'[data-part="{part}"]')
        strokes = 0
        for f in inner[part]:
            p = page.evaluate(f"cosegLabel.screenPoint({i}, {f})")
            if p is not None and p["visible"]:
                page.drag([(p["x"], p["y"]), (p["x"] + 6, p["y"] + 2)])
                strokes += 1
            if strokes == 3:
                break
    page.evaluate("cosegLabel.whenSaved()")


def innermost_first(server, shape, truth):
    """Per part, the shape's faces of that part, farthest from the
    other parts first (so that a stroke there stays inside the part)."""
    _, data = server.request("GET", f"/api/mesh/{shape}")
    v, t, f = struct.unpack("<3I", data[:12])
    pos = numpy.frombuffer(data, "<f4", 3 * v, 12).reshape(v, 3)
    tri = numpy.frombuffer(data, "<u4", 3 * t, 12 + 12 * v).reshape(t, 3)
    face = numpy.frombuffer(data, "<u4", t, 12 + 12 * v + 12 * t)
    centre = numpy.zeros((f, 3))
    numpy.add.at(centre, face, pos[tri].mean(axis=1))
    centre /= numpy.maximum(numpy.bincount(face, minlength=f), 1)[:, None]
    labels = numpy.array(truth)
    order = []
    for part in range(labels.max() + 1):
        mine, other = numpy.flatnonzero(labels == part), centre[labels != part]
        gap = numpy.array([numpy.min(numpy.linalg.norm(other - centre[i], axis=1)) for i in mine])
        order.append([int(i) for i in mine[numpy.argsort(-gap)]])
    return order


def main():
    if len(sys.argv) != 3:
        print(__doc__.split("\n\n")[1].strip(), file=sys.stderr)
        return 2
    coseg, png = sys.argv[1], sys.argv[2]
    with tempfile.TemporaryDirectory() as scratch:
        made, family = pathlib.Path(scratch) / "made", pathlib.Path(scratch) / "goblets"
        subprocess.run([coseg, "-q", "demo", "-n", "12", "--seed", "2", "--faces", "6000", "-o", str(made)], check=True)
        family.mkdir()
        for f in sorted(made.glob("*.off")):
            shutil.copy(f, family / f.name)
        server = LabelServer(coseg, family, pathlib.Path(scratch) / "out")
        try:
            fam = server.json("GET", "/api/family")
            first = fam["shapes"][0]
            names, _ = read_labels_txt(made / f"{first['id']}_labels.txt", first["faces"])
            server.json("PUT", "/api/parts", json.dumps({"parts": names, "from": [-1] * len(names)}))
            with Browser(window=(1280, 760)) as browser:
                page = browser.open(server.url)
                page.wait_for("document.body.dataset.state === 'ready'", timeout=120)
                page.evaluate("cosegLabel.setCurrent(0)")
                page.wait_for("cosegLabel.current === 0", timeout=60)
                # Strokes on the first shape, a run, then strokes on a
                # second shape as a correction, and a run again.
                for shape in (0, 1):
                    paint_parts(page, server, made, fam["shapes"][shape], len(names))
                    page.click_selector("#run")
                    page.wait_for("cosegLabel.runState === 'running'", timeout=30)
                    page.wait_for("['done', 'failed', 'cancelled'].includes(cosegLabel.runState)", timeout=600)
                    page.wait_for(f"cosegLabel.version >= {server.json('GET', '/api/state')['version']}", timeout=30)
                page.evaluate("cosegLabel.setCurrent(0)")
                page.evaluate("new Promise(r => setTimeout(r, 1000))")
                page.screenshot(png)
                if page.errors():
                    print(f"console errors: {page.errors()}", file=sys.stderr)
                    return 1
        finally:
            server.stop()
    print(f"wrote {png}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
