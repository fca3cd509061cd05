#!/usr/bin/env python3
"""The scale benchmark: how a run's time and memory grow with the set.

usage: bench-scale.py COSEG WORKDIR OUT.jsonl [SIZE ...]

SIZE is SHAPESxFACES, or SHAPESxFACES@THREADS to run on that many threads
(default: all cores); the default sizes are 50x5000 200x5000 1000x5000
200x50000 and 200x5000@1 (the speed-up from threads; the labels are the
same at every thread count).
For each, `coseg demo --kind animal` writes a family of SHAPES members of
about FACES faces (kept in WORKDIR for the next call), and `coseg run -k 4`
co-segments it with the default settings, without the descriptor cache (the
descriptors are part of the cost). One JSON line per size goes to OUT.jsonl:
wall seconds per stage (coseg.json), the peak resident memory, the memory
estimate, and the accuracy against the family's parts. After the sizes of
one face count, the growth exponent b of seconds ~ shapes^b is fitted by
least squares on the logarithms and printed. Long: about an hour on 2 cores
for the defaults (`make bench-scale`); each size prints the time it took
and an estimate of the time left.
"""
import json
import math
import os
import subprocess
import sys
import time


def run(cmd):
    subprocess.run(cmd, check=True, stdout=subprocess.DEVNULL)


def fit_exponent(points):
    """b of y = a x^b, least squares on (log x, log y)."""
    xs = [math.log(x) for x, _ in points]
    ys = [math.log(y) for _, y in points]
    mx, my = sum(xs) / len(xs), sum(ys) / len(ys)
    sxx = sum((x - mx) ** 2 for x in xs)
    return sum((x - mx) * (y - my) for x, y in zip(xs, ys)) / sxx if sxx > 0 else float("nan")


def main():
    if len(sys.argv) < 4:
        sys.exit(__doc__)
    coseg, work, out = sys.argv[1], sys.argv[2], sys.argv[3]
    sizes = sys.argv[4:] or ["50x5000", "200x5000", "1000x5000", "200x50000", "200x5000@1"]
    parsed, threads = [], []
    for s in sizes:
        try:
            size, _, t = s.partition("@")
            n, f = (int(v) for v in size.split("x"))
            threads.append(int(t) if t else 0)
        except ValueError:
            sys.exit(f"bench-scale.py: '{s}' is not SHAPESxFACES or SHAPESxFACES@THREADS")
        parsed.append((n, f))
    os.makedirs(work, exist_ok=True)
    lines, started = [], time.monotonic()
    work_units = [n * f for n, f in parsed]
    for i, (n, f) in enumerate(parsed):
        family = os.path.join(work, f"animal-{n}x{f}")
        if not os.path.isdir(family):
            run([coseg, "-q", "demo", "--kind", "animal", "-n", str(n), "--faces", str(f), "--seed", "1", "-o", family])
        result = os.path.join(work, f"out-{n}x{f}" + (f"-t{threads[i]}" if threads[i] else ""))
        t0 = time.monotonic()
        run([coseg, "-q", "--threads", str(threads[i]), "run", family, "-k", "4", "--no-cache", "--gt", family,
             "-o", result])
        wall = time.monotonic() - t0
        with open(os.path.join(result, "coseg.json")) as fh:
            record = json.load(fh)
        iterations = record.get("iterations") or []
        accuracy = iterations[-1]["accuracy"] if iterations else record.get("initial_accuracy")
        faces = sum(s["faces"] for s in record["shapes"])
        line = {"shapes": n, "threads": threads[i] or os.cpu_count(), "faces_per_shape": faces / n, "faces": faces, "wall_seconds": wall,
                "stage_seconds": record["seconds"], "peak_rss_mib": record["peak_rss_mib"],
                "estimated_peak_mib": record.get("estimated_peak_mib"), "accuracy": accuracy}
        lines.append(line)
        with open(out, "w") as fh:
            fh.write("".join(json.dumps(l) + "\n" for l in lines))
        done = sum(work_units[: i + 1])
        elapsed = time.monotonic() - started
        left = elapsed / done * (sum(work_units) - done)
        print(f"bench-scale: {n} shapes x {f} faces, {line['threads']} threads: {wall:.1f} s, {line['peak_rss_mib']:.0f} MiB, "
              f"accuracy {100 * (accuracy or 0):.1f}%; about {left / 60:.0f} min left", flush=True)
    for f in sorted({f for _, f in parsed}):
        points = [(l["shapes"], l["wall_seconds"]) for l, t in zip(lines, threads) if t == 0 and
                  abs(l["faces_per_shape"] - f) < 0.25 * f]
        if len(points) >= 2:
            print(f"bench-scale: {f} faces per shape: seconds grow as shapes^{fit_exponent(points):.2f}")


if __name__ == "__main__":
    main()
