#!/usr/bin/env python3
# SPDX-License-Identifier: GPL-3.0-or-later
"""The labeling page's speed in headless Chromium (`make bench-label`).

    bench-label.py COSEG FAMILY [--loads N] [--strokes N] [--json FILE]

Starts `coseg label FAMILY` on a scratch OUT, opens the page, and measures:
- the load: from navigation to every shape of the first page drawn
  (cosegLabel.loadMs), over N fresh tabs;
- a brush stroke: from the pointer event to the frame showing its faces
  (cosegLabel.strokeMs), over N short strokes on the first shape.
Targets (docs/label.md): load under 5 s and a stroke under 50 ms on PSB Bust
(20 shapes of about 44k faces). Prints a table and, with --json, a JSON line.
"""
import argparse
import json
import os
import pathlib
import random
import statistics
import sys
import tempfile
import time

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parent.parent / "tests" / "label"))
from cdp import Browser  # noqa: E402
from conftest import LabelServer  # noqa: E402


def summary(values):
    return {"min": min(values), "median": statistics.median(values), "max": max(values), "n": len(values)}


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("coseg")
    ap.add_argument("family")
    ap.add_argument("--loads", type=int, default=5)
    ap.add_argument("--strokes", type=int, default=30)
    ap.add_argument("--json")
    a = ap.parse_args()
    with tempfile.TemporaryDirectory() as scratch:
        server = LabelServer(a.coseg, a.family, pathlib.Path(scratch) / "out")
        try:
            server.json("PUT", "/api/parts", json.dumps({"parts": ["part"], "from": [-1]}))
            fam = server.json("GET", "/api/family")
            shapes, faces = len(fam["shapes"]), sum(s["faces"] for s in fam["shapes"])
            loads, strokes = [], []
            with Browser() as browser:
                for _ in range(a.loads):
                    page = browser.open(server.url)
                    page.wait_for("document.body.dataset.state === 'ready'", timeout=120)
                    loads.append(page.evaluate("cosegLabel.loadMs"))
                    drawn = page.evaluate("cosegLabel.pageShapes.length")
                    if len(loads) < a.loads:
                        page.close()
                assert drawn == min(shapes, drawn), drawn
                page.evaluate("cosegLabel.setCurrent(0)")
                page.wait_for("cosegLabel.screenPoint(0, 0) !== null || cosegLabel.current === 0", timeout=60)
                rng = random.Random(1)
                points = []
                for f in rng.sample(range(fam["shapes"][0]["faces"]), 2000):
                    p = page.evaluate(f"cosegLabel.screenPoint(0, {f})")
                    if p is not None and p["visible"]:
                        points.append(p)
                    if len(points) == a.strokes:
                        break
                page.click_selector('[data-part="0"]')
                for p in points:
                    page.drag([(p["x"], p["y"]), (p["x"] + 3, p["y"] + 1)])
                    time.sleep(0.05)
                page.evaluate("cosegLabel.whenSaved()")
                strokes = page.evaluate("cosegLabel.strokeMs")[-len(points):]
                errors = page.errors()
        finally:
            server.stop()
    result = {"family": os.path.basename(os.path.normpath(a.family)), "shapes": shapes, "faces": faces,
              "shapes_drawn": drawn, "load_ms": summary(loads), "stroke_ms": summary(strokes),
              "load_target_ms": 5000, "stroke_target_ms": 50, "console_errors": len(errors)}
    print(f"coseg label on {result['family']}: {shapes} shapes, {faces} faces, {drawn} drawn on the first page")
    print(f"{'':10} {'min':>8} {'median':>8} {'max':>8}   target")
    for key, target in (("load_ms", "< 5000 ms"), ("stroke_ms", "< 50 ms")):
        s = result[key]
        print(f"{key:10} {s['min']:8.1f} {s['median']:8.1f} {s['max']:8.1f}   {target} ({s['n']} runs)")
    if errors:
        print(f"console errors: {errors[:3]}")
    if a.json:
        with open(a.json, "a") as f:
            f.write(json.dumps(result) + "\n")
    return 0 if not errors else 1


if __name__ == "__main__":
    sys.exit(main())
