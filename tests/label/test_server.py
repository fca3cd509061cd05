# SPDX-License-Identifier: GPL-3.0-or-later
"""`coseg label`'s server without a browser: its refusals (token, Origin,
Host, `..`, links, oversized and malformed bodies) leave it running; strokes
reach `<id>_labels.txt` and survive a restart; parts renumber the strokes;
a run from the server gives the labels `coseg run --labeled` gives."""
import filecmp
import json
import os
import socket
import struct

from conftest import read_labels_txt, run_tool


def test_refusals_leave_the_server_running(demo, tmp_path, server_factory):
    family, _ = demo
    (tmp_path / "out").mkdir()
    (tmp_path / "secret.txt").write_text("not to be served")
    os.symlink(tmp_path / "secret.txt", tmp_path / "out" / "link.txt")
    s = server_factory(family, tmp_path / "out")
    assert s.request("GET", "/")[0] == 200
    assert s.request("GET", f"/?token={s.token}", token=False)[0] == 200
    cases = [
        ("no token", s.request("GET", "/api/family", token=False), 403),
        ("wrong token", s.request("GET", "/api/family", token=False, headers={"X-Coseg-Token": "0" * 32}), 403),
        ("foreign Origin", s.request("PUT", "/api/strokes/0", b"", headers={"Origin": "http://evil.example"}), 403),
        ("null Origin", s.request("GET", "/api/family", headers={"Origin": "null"}), 403),
        ("foreign Host", s.request("GET", "/api/family", headers={"Host": "evil.example:80"}), 403),
        ("..", s.request("GET", "/file/../secret.txt"), 403),
        ("encoded ..", s.request("GET", "/file/%2e%2e/secret.txt"), 403),
        ("a link", s.request("GET", "/file/link.txt"), 403),
        ("absent file", s.request("GET", "/file/nothing.txt"), 404),
        ("absent shape", s.request("GET", "/api/mesh/99"), 404),
        ("bad strokes length", s.request("PUT", "/api/strokes/0", b"\0\0\0"), 400),
        ("part out of range", s.put_strokes(0, [5] * s.faces(0)), 400),
        ("bad parts JSON", s.request("PUT", "/api/parts", b"{not json"), 400),
        ("run with nothing painted", s.request("POST", "/api/run"), 400),
    ]
    for name, (status, body), want in cases:
        assert status == want, f"{name}: {status} {body[:200]!r}"
        assert "error" in json.loads(body), name
        assert s.alive(), f"the server stopped answering after: {name}"
    # A body over 64 MiB: 413, and the server goes on.
    sock = socket.create_connection(("127.0.0.1", s.port))
    sock.sendall(f"PUT /api/strokes/0 HTTP/1.1\r\nHost: 127.0.0.1:{s.port}\r\nX-Coseg-Token: {s.token}\r\n"
                 f"Content-Length: {65 << 20}\r\n\r\n".encode() + b"\0" * (1 << 20))
    reply = sock.recv(4096).decode(errors="replace")
    sock.close()
    assert reply.startswith("HTTP/1.1 413"), reply[:200]
    assert s.alive()
    # A malformed request line: 400, and the server goes on.
    sock = socket.create_connection(("127.0.0.1", s.port))
    sock.sendall(b"NOT A REQUEST\r\n\r\n")
    reply = sock.recv(4096).decode(errors="replace")
    sock.close()
    assert reply.startswith("HTTP/1.1 400"), reply[:200]
    assert s.alive()
    # The family's own files are served.
    assert s.request("GET", "/file/" + sorted(p.name for p in family.iterdir())[0])[0] == 200


def test_strokes_reach_label_files_and_survive_a_restart(demo, tmp_path, server_factory):
    family, _ = demo
    out = tmp_path / "out"
    s = server_factory(family, out)
    fam = s.json("PUT", "/api/parts", json.dumps({"parts": ["cup", "stem", "base"], "from": [-1, -1, -1]}))
    assert [p["name"] for p in fam["parts"]] == ["cup", "stem", "base"]
    faces = s.faces(1)
    labels = [-1] * faces
    for f in range(0, 40):
        labels[f] = 0
    for f in range(100, 130):
        labels[f] = 2
    status, body = s.put_strokes(1, labels)
    assert status == 200, body
    stem = fam["shapes"][1]["id"]
    names, read = read_labels_txt(out / "strokes" / f"{stem}_labels.txt", faces)
    assert names == ["cup", "stem", "base"] and read == labels
    # Renaming and deleting parts renumbers the painted faces.
    fam = s.json("PUT", "/api/parts", json.dumps({"parts": ["bowl", "foot"], "from": [0, 2]}))
    assert [p["name"] for p in fam["parts"]] == ["bowl", "foot"]
    want = [0 if l == 0 else 1 if l == 2 else -1 for l in labels]
    assert struct.unpack(f"<{faces}i", s.request("GET", "/api/strokes/1")[1]) == tuple(want)
    fam = s.json("PUT", "/api/parts", json.dumps({"parts": ["foot"], "from": [1]}))
    want = [0 if l == 2 else -1 for l in labels]
    assert struct.unpack(f"<{faces}i", s.request("GET", "/api/strokes/1")[1]) == tuple(want)
    assert fam["shapes"][1]["painted"] == 30
    assert s.stop() == 0, "coseg label did not stop cleanly on SIGTERM"
    again = server_factory(family, out)
    assert [p["name"] for p in again.json("GET", "/api/family")["parts"]] == ["foot"]
    assert struct.unpack(f"<{faces}i", again.request("GET", "/api/strokes/1")[1]) == tuple(want)


def test_a_run_gives_the_labels_of_coseg_run_labeled(coseg_exe, demo, tmp_path, server_factory):
    family, truth = demo
    out = tmp_path / "out"
    s = server_factory(family, out)
    fam = s.json("GET", "/api/family")
    stem = fam["shapes"][0]["id"]
    names, gt = read_labels_txt(truth / f"{stem}_labels.txt", fam["shapes"][0]["faces"])
    s.json("PUT", "/api/parts", json.dumps({"parts": names, "from": [-1] * len(names)}))
    # Every fourth face of the first shape, with its true part.
    strokes = [l if f % 4 == 0 else -1 for f, l in enumerate(gt)]
    assert s.put_strokes(0, strokes)[0] == 200
    assert s.json("POST", "/api/run")["state"] == "running"
    assert s.request("POST", "/api/run")[0] == 409
    run = s.wait_run()
    assert run["state"] == "done", run
    assert s.json("GET", "/api/family")["shapes"][2]["labeled"]
    status, data = s.request("GET", "/api/labels/2")
    faces2, has_labels, has_conf = struct.unpack("<3I", data[:12])
    assert (has_labels, has_conf) == (1, 1) and len(data) == 12 + 8 * faces2
    by_cli = tmp_path / "cli"
    run_tool(coseg_exe, "-q", "run", family, "--labeled", out / "strokes", "-o", by_cli)
    for shape in fam["shapes"]:
        assert filecmp.cmp(out / f"{shape['id']}.seg", by_cli / f"{shape['id']}.seg", shallow=False), shape["id"]
    # The run's outputs did not take the strokes away.
    assert (out / "strokes" / f"{stem}_labels.txt").exists()
    assert json.loads((out / "coseg.json").read_text())["part_names"] == names
