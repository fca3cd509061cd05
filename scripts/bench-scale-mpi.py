#!/usr/bin/env python3
"""The MPI scale benchmark: coseg-mpi at 1, 2 and 4 ranks against the plain
coseg, on one machine.

usage: bench-scale-mpi.py COSEG COSEG_MPI MPIRUN WORKDIR OUT.jsonl [SIZE ...]

SIZE is SHAPESxFACES (default: 1000x5000 4000x5000@4). For each, `coseg
demo --kind animal` writes a family (kept in WORKDIR), and it is
co-segmented with `-k 4`, the defaults and no descriptor cache by:
  - the plain coseg on 2 threads;
  - coseg-mpi under mpirun at 1 rank of 2 threads, 2 ranks of 1 thread and
    4 ranks of 1 thread (oversubscribed on 2 cores), on loopback.
Every run's .seg files must equal the plain run's (the script stops
otherwise). A SIZE ending in @4 is run by coseg-mpi at 4 ranks alone,
for the weak scaling's memory: its labels are not checked. One JSON line per run goes to OUT.jsonl: wall seconds, seconds
by stage (coseg.json), each rank's peak memory and what its shares moved
and waited, by topic (coseg-mpi --rank-stats), the shares' bytes per
refinement pass, and the input meshes' vertex and face bytes. Then the
issue's ratios are printed: 2 ranks against the plain run by stage, the
largest rank's peak at 4 ranks against the plain run's, the largest at 4
ranks on the largest size against 1 rank on the smallest, and the bytes
per pass against the meshes' bytes. Long: about 20 minutes for 1000x5000
on 2 cores, and about 27 more for 4000x5000@4 (`make bench-scale-mpi`).
"""
import json
import os
import pathlib
import shutil
import subprocess
import sys
import time

REFINE_TOPICS = ("labels", "samples", "cluster models")


def mesh_bytes(family):
    """The vertex (3 doubles) and face (3 ints) bytes of the family's OFF files."""
    total = 0
    for f in sorted(pathlib.Path(family).glob("*.off")):
        with open(f) as fh:
            fh.readline()
            v, t = (int(x) for x in fh.readline().split()[:2])
        total += v * 24 + t * 12
    return total


def make_family(coseg, family, n, f):
    """n demo animals of about f faces: `coseg demo` writes at most 1,000 a
    family, so larger ones are blocks of 1,000 at seeds 1, 2, ..., each
    block's files named with its seed (s2_animal_0001.off)."""
    if n <= 1000:
        subprocess.run([coseg, "-q", "demo", "--kind", "animal", "-n", str(n), "--faces", str(f), "--seed", "1",
                        "-o", family], check=True)
        return
    staging = family + ".blocks"
    for seed, first in enumerate(range(0, n, 1000), start=1):
        block = os.path.join(staging, str(seed))
        subprocess.run([coseg, "-q", "demo", "--kind", "animal", "-n", str(min(1000, n - first)), "--faces", str(f),
                        "--seed", str(seed), "-o", block], check=True)
        for p in pathlib.Path(block).iterdir():
            os.renames(p, os.path.join(staging, "all", f"s{seed}_{p.name}"))
    os.rename(os.path.join(staging, "all"), family)
    shutil.rmtree(staging)


def seg_files(folder):
    return {p.name: p.read_bytes() for p in sorted(pathlib.Path(folder).glob("*.seg"))}


def peak_mib_of(cmd):
    """Runs cmd under /usr/bin/time; its wall seconds and peak memory (MiB)."""
    t0 = time.monotonic()
    r = subprocess.run(["/usr/bin/time", "-f", "PEAK %M", *cmd], capture_output=True, text=True)
    if r.returncode != 0:
        sys.exit(f"bench-scale-mpi: {' '.join(cmd)} failed: {r.stderr}")
    peak = [int(l.split()[1]) / 1024 for l in r.stderr.splitlines() if l.startswith("PEAK ")]
    return time.monotonic() - t0, peak[-1] if peak else None


def write_lines(out, lines):
    with open(out, "w") as fh:
        fh.write("".join(json.dumps(l) + "\n" for l in lines))


def run_mpi(coseg_mpi, mpirun, work, family, n, f, ranks, threads, inputs, expected):
    """One coseg-mpi run; its JSON line. With `expected` (the plain run's
    .seg files), the run's must equal them."""
    result = os.path.join(work, f"mpi-{n}x{f}-np{ranks}")
    stats = result + ".ranks.json"
    t0 = time.monotonic()
    # --bind-to none: with 2 ranks or fewer OpenMPI binds each to one
    # core, which would hold a rank of 2 threads to one.
    subprocess.run([mpirun, "--allow-run-as-root", "--oversubscribe", "--bind-to", "none",
                    "--mca", "btl_tcp_if_include", "lo", "-np", str(ranks), coseg_mpi, "-q", "--threads", str(threads),
                    "--rank-stats", stats, "run", family, "-k", "4", "--no-cache", "-o", result], check=True)
    wall = time.monotonic() - t0
    if expected is not None and seg_files(result) != expected:
        sys.exit(f"bench-scale-mpi: {result}: the labels differ from the plain run's")
    record = json.load(open(os.path.join(result, "coseg.json")))
    ranks_json = json.load(open(stats))["ranks"]
    per_pass = []
    for r in ranks_json:
        shares = r.get("shares", {})
        passes = shares.get("labels", {}).get("calls", 0)
        moved = sum(shares.get(t, {}).get("bytes_in", 0) for t in REFINE_TOPICS)
        per_pass.append(moved / passes if passes else 0)
    line = {"shapes": n, "faces_per_shape": f, "tool": "coseg-mpi", "ranks": ranks, "threads": threads,
            "wall_seconds": wall, "stage_seconds": record["seconds"],
            "peak_rss_mib": [r["peak_rss_mib"] for r in ranks_json],
            "shares": [r.get("shares", {}) for r in ranks_json],
            "bytes_in_per_pass": per_pass, "mesh_bytes": inputs, "labels_checked": expected is not None}
    print(f"bench-scale-mpi: {n}x{f} coseg-mpi, {ranks} ranks x {threads} threads: {wall:.1f} s, peaks "
          f"{', '.join(f'{p:.0f}' for p in line['peak_rss_mib'])} MiB, {max(per_pass) / 1e6:.2f} MB in per pass "
          f"({100 * max(per_pass) / inputs:.2f}% of the meshes' bytes)", flush=True)
    return line


def main():
    if len(sys.argv) < 6:
        sys.exit(__doc__)
    coseg, coseg_mpi, mpirun, work, out = sys.argv[1:6]
    specs = sys.argv[6:] or ["1000x5000", "4000x5000@4"]
    sizes = [tuple(int(v) for v in s.split("@")[0].split("x")) for s in specs]
    alone = {size for size, spec in zip(sizes, specs) if spec.endswith("@4")}
    os.makedirs(work, exist_ok=True)
    lines = []
    for n, f in sizes:
        family = os.path.join(work, f"animal-{n}x{f}")
        if not os.path.isdir(family):
            make_family(coseg, family, n, f)
        inputs = mesh_bytes(family)
        if (n, f) in alone:
            lines.append(run_mpi(coseg_mpi, mpirun, work, family, n, f, 4, 1, inputs, None))
            write_lines(out, lines)
            continue
        plain = os.path.join(work, f"plain-{n}x{f}")
        wall, peak = peak_mib_of([coseg, "-q", "--threads", "2", "run", family, "-k", "4", "--no-cache", "-o", plain])
        record = json.load(open(os.path.join(plain, "coseg.json")))
        lines.append({"shapes": n, "faces_per_shape": f, "tool": "coseg", "ranks": 1, "threads": 2, "wall_seconds": wall,
                      "stage_seconds": record["seconds"], "peak_rss_mib": [peak], "mesh_bytes": inputs})
        print(f"bench-scale-mpi: {n}x{f} coseg, 2 threads: {wall:.1f} s, {peak:.0f} MiB", flush=True)
        expected = seg_files(plain)
        for ranks, threads in [(1, 2), (2, 1), (4, 1)]:
            lines.append(run_mpi(coseg_mpi, mpirun, work, family, n, f, ranks, threads, inputs, expected))
            write_lines(out, lines)
    write_lines(out, lines)

    def find(n, tool, ranks):
        return next((l for l in lines if l["shapes"] == n and l["tool"] == tool and l["ranks"] == ranks), None)

    for n, f in sizes:
        if (n, f) in alone:
            continue
        plain, two, four = find(n, "coseg", 1), find(n, "coseg-mpi", 2), find(n, "coseg-mpi", 4)
        ratios = {k: two["stage_seconds"][k] / plain["stage_seconds"][k]
                  for k in ("descriptors", "patches", "initial", "refine") if plain["stage_seconds"][k] > 0}
        print(f"bench-scale-mpi: {n}x{f}: 2 ranks / plain by stage: " +
              ", ".join(f"{k} {v:.2f}" for k, v in ratios.items()) + " (target <= 1.2)")
        print(f"bench-scale-mpi: {n}x{f}: largest rank at 4 ranks / plain peak: "
              f"{max(four['peak_rss_mib']) / plain['peak_rss_mib'][0]:.2f} (target <= 0.35)")
    if len(sizes) > 1:
        small, large = find(sizes[0][0], "coseg-mpi", 1), find(sizes[-1][0], "coseg-mpi", 4)
        print(f"bench-scale-mpi: largest rank, 4 ranks on {sizes[-1][0]} / 1 rank on {sizes[0][0]}: "
              f"{max(large['peak_rss_mib']) / max(small['peak_rss_mib']):.2f} (target <= 1.25)")


if __name__ == "__main__":
    main()
