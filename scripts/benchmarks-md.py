#!/usr/bin/env python3
"""Writes BENCHMARKS.md from the JSON Lines of `coseg bench --json`.

usage: benchmarks-md.py BENCH.jsonl PAPER.csv COMMAND [MERGED.jsonl MERGED_COMMAND] > BENCHMARKS.md

MERGED.jsonl, optional, is a run of `coseg bench --label-scheme` on the
categories whose labels the scheme merges; its table shows those categories
beside the first run, with the mean over all categories recomputed.

The table is made from the measured JSON only, never typed by hand, with the
paper's Table 1 beside it and the machine it ran on.
"""
import csv
import json
import os
import platform
import subprocess
import sys


def machine():
    cpu = platform.processor() or "unknown CPU"
    try:
        with open("/proc/cpuinfo") as f:
            for line in f:
                if line.startswith("model name"):
                    cpu = line.split(":", 1)[1].strip()
                    break
    except OSError:
        pass
    mem = ""
    try:
        with open("/proc/meminfo") as f:
            kib = int(f.readline().split()[1])
            mem = f", {kib / 1024 / 1024:.0f} GiB memory"
    except (OSError, ValueError, IndexError):
        pass
    return f"{cpu}, {os.cpu_count()} cores{mem}, {platform.system()} {platform.release()}"


def main():
    if len(sys.argv) not in (4, 6):
        sys.exit(__doc__)
    rows = [json.loads(line) for line in open(sys.argv[1]) if line.strip()]
    paper = {}
    with open(sys.argv[2]) as f:
        for r in csv.DictReader(f):
            paper[r["category"]] = float(r["accuracy_percent"])
    try:
        commit = subprocess.run(["git", "rev-parse", "--short", "HEAD"], capture_output=True, text=True).stdout.strip()
    except OSError:
        commit = ""
    out = ["# Benchmarks", "",
           "Written by `scripts/benchmarks-md.py` from the JSON Lines of `coseg bench`; do not edit by hand.", "",
           f"- command: `{sys.argv[3]}`",
           f"- machine: {machine()}",
           f"- commit: {commit or 'unknown'}", "",
           "Accuracy is the paper's Eq. 8 (area-weighted fraction of correctly labeled faces) with one",
           "label mapping for the whole category, averaged over its shapes; 'per shape' maps each shape",
           "separately. k is the number of ground-truth labels in the category; one fixed set of defaults;",
           "'used' is the number of clusters that hold at least 0.1% of the area at the end (the refinement can empty one).", "",
           "| category | shapes | faces | k | used | accuracy % | per shape % | Rand index error % | initial % | seconds | peak MiB | paper % |",
           "|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|"]
    def pct(v):
        return "-" if v is None else f"{100 * v:.1f}"
    for r in rows:
        p = paper.get(r["category"])
        out.append(f"| {r['category']} | {r['shapes']} | {r['faces']:.0f} | {r['clusters']} | {r.get('clusters_used', '-')} | "
                   f"{pct(r['accuracy'])} | {pct(r['accuracy_per_shape'])} | {pct(r['rand_index_error'])} | {pct(r['initial_accuracy'])} | "
                   f"{r['seconds']:.1f} | {r['peak_rss_mib']:.0f} | {'-' if p is None else f'{p:.1f}'} |")
    if rows:
        n = len(rows)
        mean = lambda key: sum(r[key] for r in rows if r[key] is not None) / max(1, sum(r[key] is not None for r in rows))
        ps = [paper[r["category"]] for r in rows if r["category"] in paper]
        out.append(f"| **mean** | {sum(r['shapes'] for r in rows)} | {mean('faces'):.0f} | | | **{pct(mean('accuracy'))}** | "
                   f"{pct(mean('accuracy_per_shape'))} | {pct(mean('rand_index_error'))} | {pct(mean('initial_accuracy'))} | "
                   f"{mean('seconds'):.1f} | {max(r['peak_rss_mib'] for r in rows):.0f} | "
                   f"{(sum(ps) / len(ps)) if ps else 0:.1f} |")
        out.append("")
        out.append(f"{n} categories. The paper reports 90.5% mean accuracy over these 15 categories "
                   "(91.6% over its 23) and about 8 minutes per 20-shape category on a 2010 dual-core CPU.")
    if len(sys.argv) == 6 and rows:
        merged = {r["category"]: r for r in (json.loads(line) for line in open(sys.argv[4]) if line.strip())}
        base = {r["category"]: r for r in rows}
        out += ["", "## With the paper's label merges (a guess)", "",
                "The paper (section 6) merged \"the labels for the categories with too detailed labels, e.g. airplane,",
                "armadillo and hand categories, according to a specific labeling scheme\", and used 15 of the 20",
                "Human models; it gives neither the scheme nor the models. `bench/paper-label-scheme.csv` is a guess",
                "(Airplane: engine into wing; Armadillo: ear into head, hand into lowerArm, foot into lowerLeg;",
                "Hand: the four fingers into one), and k becomes the number of merged parts.", "",
                f"- command: `{sys.argv[5]}`", "",
                "| category | k | accuracy % | initial % | k (own labels) | accuracy % (own labels) | paper % |",
                "|---|---:|---:|---:|---:|---:|---:|"]
        for c, m in merged.items():
            b = base.get(c)
            p = paper.get(c)
            out.append(f"| {c} | {m['clusters']} | {pct(m['accuracy'])} | {pct(m['initial_accuracy'])} | "
                       f"{b['clusters'] if b else '-'} | {pct(b['accuracy']) if b else '-'} | {'-' if p is None else f'{p:.1f}'} |")
        acc = [merged[c]["accuracy"] if c in merged else r["accuracy"] for c, r in base.items()]
        out += ["", f"Mean over the {len(acc)} categories with these merged (the others as above): "
                f"**{pct(sum(acc) / len(acc))}%**."]
    print("\n".join(out))


if __name__ == "__main__":
    main()
