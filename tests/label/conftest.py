# SPDX-License-Identifier: GPL-3.0-or-later
"""Fixtures of the labeling page's tests: the coseg tool (COSEG_EXE, set by
ctest), a demo family of meshes without their truth, and `coseg label`
serving it (LabelServer)."""
import http.client
import json
import os
import pathlib
import select
import shutil
import struct
import subprocess
import time
import urllib.parse

import pytest


@pytest.fixture(scope="session")
def coseg_exe():
    exe = os.environ.get("COSEG_EXE")
    if not exe:
        pytest.fail("COSEG_EXE is not set: run these tests through ctest (make test)")
    return exe


def run_tool(exe, *args, check=True):
    """Runs the coseg tool; returns the CompletedProcess (text)."""
    result = subprocess.run([exe, *map(str, args)], capture_output=True, text=True)
    if check and result.returncode != 0:
        raise AssertionError(f"coseg {' '.join(map(str, args))} exited {result.returncode}: {result.stderr}")
    return result


@pytest.fixture(scope="session")
def demo(coseg_exe, tmp_path_factory):
    """Four demo goblets: (folder of the meshes alone, folder of their truth)."""
    made = tmp_path_factory.mktemp("demo")
    run_tool(coseg_exe, "-q", "demo", "-n", 4, "--seed", 3, "--faces", 3000, "-o", made)
    meshes = tmp_path_factory.mktemp("family")
    for f in sorted(made.glob("*.off")):
        shutil.copy(f, meshes / f.name)
    return meshes, made


def read_labels_txt(path, faces):
    """A `<id>_labels.txt` as (part names in order, a part id per face, -1 free)."""
    lines = pathlib.Path(path).read_text().split("\n")
    names, labels, i = [], [-1] * faces, 0
    while i < len(lines):
        if not lines[i].strip():
            i += 1
            continue
        names.append(lines[i].strip())
        for tok in lines[i + 1].split():
            labels[int(tok) - 1] = len(names) - 1
        i += 2
    return names, labels


class LabelServer:
    """`coseg label FAMILY -o OUT --port 0`, running; the URL it printed."""

    def __init__(self, exe, family, out, *extra):
        self.proc = subprocess.Popen([exe, "label", str(family), "-o", str(out), "--port", "0", *map(str, extra)],
                                     stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        self.out = pathlib.Path(out)
        line = self._read_line(120)
        assert line.startswith("coseg label: http://127.0.0.1:"), f"no URL printed: {line!r}"
        self.url = line.split(": ", 1)[1].strip()
        parsed = urllib.parse.urlparse(self.url)
        self.port = parsed.port
        self.token = urllib.parse.parse_qs(parsed.query)["token"][0]

    def _read_line(self, seconds):
        deadline = time.time() + seconds
        while time.time() < deadline:
            if self.proc.poll() is not None:
                raise AssertionError(f"coseg label exited {self.proc.returncode}: {self.proc.stderr.read()}")
            ready, _, _ = select.select([self.proc.stdout], [], [], 0.5)
            if ready:
                return self.proc.stdout.readline()
        raise AssertionError("coseg label printed no URL")

    def request(self, method, path, body=None, headers=None, token=True):
        """(status, body bytes) of one request; the token as a header unless token=False."""
        conn = http.client.HTTPConnection("127.0.0.1", self.port, timeout=60)
        h = {"X-Coseg-Token": self.token} if token else {}
        h.update(headers or {})
        conn.request(method, path, body=body, headers=h)
        r = conn.getresponse()
        data = r.read()
        conn.close()
        return r.status, data

    def json(self, method, path, body=None):
        status, data = self.request(method, path, body)
        assert status == 200, f"{method} {path}: {status} {data[:300]!r}"
        return json.loads(data)

    def faces(self, shape):
        status, data = self.request("GET", f"/api/strokes/{shape}")
        assert status == 200
        return len(data) // 4

    def put_strokes(self, shape, labels):
        return self.request("PUT", f"/api/strokes/{shape}", struct.pack(f"<{len(labels)}i", *labels))

    def wait_run(self, seconds=600):
        deadline = time.time() + seconds
        while time.time() < deadline:
            run = self.json("GET", "/api/run")
            if run["state"] != "running":
                return run
            time.sleep(0.3)
        raise AssertionError("the run did not end")

    def alive(self):
        return self.request("GET", "/api/state")[0] == 200

    def stop(self):
        if self.proc.poll() is None:
            self.proc.terminate()
            try:
                self.proc.wait(30)
            except subprocess.TimeoutExpired:
                self.proc.kill()
                self.proc.wait()
        return self.proc.returncode


@pytest.fixture
def server_factory(coseg_exe):
    started = []

    def start(family, out, *extra):
        s = LabelServer(coseg_exe, family, out, *extra)
        started.append(s)
        return s

    yield start
    codes = [s.stop() for s in started]
    assert all(c == 0 for c in codes), f"coseg label did not stop cleanly on SIGTERM: exit codes {codes}"
