#!/usr/bin/env python3
"""Writes BENCHMARKS.md from the JSON Lines of `coseg bench --json`.

usage: benchmarks-md.py --guided GUIDED.jsonl COMMAND --into BENCHMARKS.md
       benchmarks-md.py --objective NAMES FILES COMMAND --into BENCHMARKS.md
       benchmarks-md.py --label LABEL.jsonl COMMAND --into BENCHMARKS.md
       benchmarks-md.py --mpi MPI.jsonl COMMAND --into BENCHMARKS.md
       benchmarks-md.py [--commit REV] [--scale SCALE.jsonl] [--held-out A.jsonl,B.jsonl,... COMMAND]
                        [--held-out-commit REV] [--levels LEVELS.jsonl COMMAND] [--seeds A.jsonl,B.jsonl,... COMMAND]
                        [--preset-paper PAPER_PRESET.jsonl COMMAND] [--guided GUIDED.jsonl COMMAND]
                        BENCH.jsonl PAPER.csv COMMAND [MERGED.jsonl MERGED_COMMAND] > BENCHMARKS.md

--commit names the commit BENCH.jsonl was measured at, where that is not
HEAD (the sections below name their own commands); --held-out-commit REV
that of the --held-out runs, where they are older.

SCALE.jsonl, optional, is the output of scripts/bench-scale.py (`make
bench-scale`): a table of how time and memory grow with the set.

--held-out takes runs of `coseg bench --held-out N`, one per seed (COMMAND
with {seed} for the seed): a table of the held-out shapes labeled by the
model of the others (`coseg apply`) against co-segmented with them, per
category and seed, with the means over the seeds.

--levels takes a run of `coseg bench --levels-scheme`: the coarser level
of each category the scheme merges, beside a direct run at that k when
MERGED.jsonl has it.

--seeds takes runs of `coseg bench --seed N`, one per seed (COMMAND with
{seed}): each category's accuracy per seed, its mean and its range (max -
min), and the parts each seed left missing.

--preset-paper takes a run of `coseg bench --preset paper`: the published
method as written, per category beside the defaults of BENCH.jsonl.

--guided takes a run of `coseg bench --labeled 1,3,strokes --human H`:
per category and protocol the guided accuracy by part name (mean and range
over the 5 choices of labeled shapes), beside the unsupervised accuracy of
BENCH.jsonl and Kalogerakis et al.'s 93.8%. With --into FILE instead of
BENCH.jsonl and the rest, only that section of FILE (an earlier output of
this script, whose first table gives the unsupervised accuracies) is
written anew, in place.

--objective NAMES FILES COMMAND takes runs of `coseg bench --objective`
(comma-separated names and JSON Lines files, today's defaults first, e.g.
defaults,paper): per category the objective of the truth and of our
labels, which is lower, and the accuracy of a run from the truth. Only
with --into: that section of FILE is written anew, in place.

--label takes the JSON Lines of scripts/bench-label.py (`make
bench-label`), one line per family: the labeling page's load and stroke
latency in headless Chromium. Only with --into: that section of FILE is
written anew, in place.

MERGED.jsonl, optional, is a run of `coseg bench --label-scheme` on the
categories whose labels the scheme merges; its table shows those categories
beside the first run, with the mean over all categories recomputed.

Where BENCH.jsonl comes from `coseg bench --human`, a second table gives the
measures against the benchmark's human segmentations, with the paper's
Fig. 10 means beside ours.

The table is made from the measured JSON only, never typed by hand, with the
paper's Table 1 beside it and the machine it ran on.
"""
import csv
import json
import math
import os
import platform
import subprocess
import sys


def pct(v):
    return "-" if v is None else f"{100 * v:.1f}"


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


# The paper's Fig. 10: mean Rand index error over its PSB categories (the
# paper gives no per-category values).
PAPER_FIG10_RAND_INDEX_ERROR = {"Meng et al. 2013": 10.8, "Huang et al. 2011": 10.1}

HUMAN_COLUMNS = [  # (key, heading, percent?)
    ("human_rand_index_error", "Rand index error %", True),
    ("human_rand_index_error_area", "RI error % (area)", True),
    ("human_rand_index_error_labels", "RI error % (labels as they are)", True),
    ("human_cut_discrepancy", "cut discrepancy", False),
    ("human_hamming", "Hamming %", True),
    ("human_hamming_rm", "Rm %", True),
    ("human_hamming_rf", "Rf %", True),
    ("human_gce", "GCE %", True),
    ("human_lce", "LCE %", True),
]


def human_table(rows):
    """The measures against the human segmentations, where the rows have them."""
    rows = [r for r in rows if r.get("human_rand_index_error") is not None]
    if not rows:
        return []

    def cell(v, percent):
        if v is None:
            return "-"
        return f"{100 * v:.1f}" if percent else f"{v:.3f}"

    def mean(key):
        values = [r[key] for r in rows if r.get(key) is not None]
        return sum(values) / len(values) if values else None

    out = ["", "## Against the human segmentations (Chen et al. 2009)", "",
           "The Princeton Segmentation Benchmark's own measures, against the segmentations that people drew",
           "for each mesh (5 to 18 per mesh), each averaged over a mesh's segmentations and then over the",
           "category's shapes. Each co-segmentation label is split into its connected pieces first (the human",
           "segments are regions; a label covering four legs is four pieces); 'labels as they are' skips that",
           "split. The Rand index error counts pairs of faces as Chen et al. define it (and weighted by area);",
           "Hamming distance and consistency errors are area weighted; the cut discrepancy uses geodesic",
           "distances along the mesh edges over the mean distance to the centroid. See docs/eval.md.", "",
           "| category | shapes | segmentations | " + " | ".join(h for _, h, _ in HUMAN_COLUMNS) + " |",
           "|---|---:|---:|" + "---:|" * len(HUMAN_COLUMNS)]
    for r in rows:
        out.append(f"| {r['category']} | {r['shapes']} | {r.get('human_segmentations', '-')} | " +
                   " | ".join(cell(r.get(k), p) for k, _, p in HUMAN_COLUMNS) + " |")
    out.append(f"| **mean** | {sum(r['shapes'] for r in rows)} | {sum(r.get('human_segmentations', 0) for r in rows)} | " +
               " | ".join((f"**{cell(mean(k), p)}**" if k == "human_rand_index_error" else cell(mean(k), p))
                          for k, _, p in HUMAN_COLUMNS) + " |")
    ours = mean("human_rand_index_error")
    labels = mean("human_rand_index_error_labels")
    paper = ", ".join(f"{v:.1f}% for {k}" for k, v in PAPER_FIG10_RAND_INDEX_ERROR.items())
    out += ["", f"Mean Rand index error against the human segmentations: **{100 * ours:.1f}%** here over "
            f"{len(rows)} categories ({100 * labels:.1f}% on the labels as they are). The paper's Fig. 10 gives only "
            f"means over its PSB categories: {paper} (lower is better)."]
    return out


def stage_table(rows):
    """Wall seconds by stage and the category's own peak memory."""
    rows = [r for r in rows if "stage_seconds" in r]
    if not rows:
        return []
    stages = ["graph", "descriptors", "patches", "initial", "refine"]
    out = ["", "## Seconds by stage", "",
           "Wall seconds of each stage of the run (the per-shape stages run the shapes in parallel; 'initial' and",
           "'refine' add up every restart), the whole category from loading to its score, and the category's own",
           "peak resident memory (the benchmark process returns freed memory and resets its peak before each",
           "category), with the estimate that `coseg run` checks against the free memory before the heavy work.",
           "Descriptors come from the cache when it holds them (`coseg bench` keeps one).", "",
           "| category | faces | " + " | ".join(stages) + " | category seconds | peak MiB | estimated MiB |",
           "|---|---:|" + "---:|" * (len(stages) + 3)]
    for r in rows:
        st = r["stage_seconds"]
        out.append(f"| {r['category']} | {r['faces']:.0f} | " + " | ".join(f"{st[k]:.1f}" for k in stages) +
                   f" | {r['seconds']:.1f} | {r['peak_rss_mib']:.0f} | {r.get('estimated_peak_mib', 0):.0f} |")
    n = len(rows)
    out.append("| **mean** | | " + " | ".join(f"{sum(r['stage_seconds'][k] for r in rows) / n:.1f}" for k in stages) +
               f" | {sum(r['seconds'] for r in rows) / n:.1f} | {max(r['peak_rss_mib'] for r in rows):.0f} | |")
    return out


def scale_table(path):
    rows = [json.loads(line) for line in open(path) if line.strip()]
    if not rows:
        return []
    out = ["", "## Growth with the set", "",
           "`make bench-scale` (scripts/bench-scale.py): synthetic animal families (`coseg demo --kind animal --faces F`),",
           "`coseg run -k 4` with the default settings and no descriptor cache, on this machine. Seconds by stage from",
           "coseg.json; the exponent b fits seconds ~ shapes^b over the sizes of one face count.", "",
           "| shapes | threads | faces per shape | descriptors s | patches s | initial s | refine s | total s | peak MiB | estimated MiB | accuracy % |",
           "|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|"]
    for r in rows:
        st = r["stage_seconds"]
        out.append(f"| {r['shapes']} | {r.get('threads', '-')} | {r['faces_per_shape']:.0f} | {st['descriptors']:.1f} | {st['patches']:.1f} | "
                   f"{st['initial']:.1f} | {st['refine']:.1f} | {r['wall_seconds']:.1f} | {r['peak_rss_mib']:.0f} | "
                   f"{r.get('estimated_peak_mib') or 0:.0f} | {100 * (r.get('accuracy') or 0):.1f} |")
    groups = {}
    full = max((r.get("threads", 0) for r in rows), default=0)
    for r in rows:
        if r.get("threads", full) != full:
            continue
        groups.setdefault(round(r["faces_per_shape"], -3), []).append(r)
    for faces, g in sorted(groups.items()):
        if len(g) < 2:
            continue
        xs = [math.log(r["shapes"]) for r in g]
        ys = [math.log(r["wall_seconds"]) for r in g]
        mx, my = sum(xs) / len(xs), sum(ys) / len(ys)
        b = sum((x - mx) * (y - my) for x, y in zip(xs, ys)) / sum((x - mx) ** 2 for x in xs)
        out += ["", f"About {faces:.0f} faces per shape: seconds grow as shapes^{b:.2f} "
                f"({', '.join(str(r['shapes']) for r in g)} shapes, {full} threads)."]
    for r in rows:
        if r.get("threads", full) == full:
            continue
        same = [q for q in rows if q.get("threads") == full and q["shapes"] == r["shapes"] and
                abs(q["faces_per_shape"] - r["faces_per_shape"]) < 1]
        if same:
            out += ["", f"{r['shapes']} shapes of about {r['faces_per_shape']:.0f} faces: {r['wall_seconds']:.1f} s on "
                    f"{r['threads']} thread(s), {same[0]['wall_seconds']:.1f} s on {full} "
                    f"(a speed-up of {r['wall_seconds'] / same[0]['wall_seconds']:.2f}); accuracy "
                    f"{100 * (r.get('accuracy') or 0):.1f}% and {100 * (same[0].get('accuracy') or 0):.1f}%."]
    return out


def held_out_table(paths, command, commit=None):
    runs = []
    for path in paths:
        rows = [json.loads(line) for line in open(path) if line.strip()]
        runs.append({r["category"]: r for r in rows if r.get("held_out")})
    categories = [c for c in runs[0]] if runs else []
    out = ["", "## Labeling new shapes (`coseg apply`)", "",
           "In each category the first shapes (in name order) are co-segmented and their model labels the last",
           f"{next(iter(runs[0].values()))['held_out']['shapes'] if runs and runs[0] else 5}, which are scored with the first ones' set mapping ('applied'); 'together'",
           "is the same shapes' accuracy in the run of all 20, under its mapping; 'solved' is the first ones' own",
           "set accuracy. Seconds are per held-out shape: all of `apply`, and its descriptors alone.", "",
           f"- command: `{command}`, seeds 1 to {len(runs)}" + (f", at commit {commit}" if commit else ""), "",
           "| category | " + " | ".join(f"together % s{i + 1} | applied % s{i + 1}" for i in range(len(runs))) +
           " | together % mean | applied % mean | difference | solved % mean | seconds | of it descriptors |",
           "|---|" + "---:|" * (2 * len(runs) + 6)]
    diffs, together_all, applied_all = [], [], []
    for c in categories:
        cells, t, a, s, sec, desc = [], [], [], [], [], []
        for run in runs:
            h = run.get(c, {}).get("held_out")
            if not h:
                cells += ["-", "-"]
                continue
            cells += [pct(h["together_accuracy"]), pct(h["applied_accuracy"])]
            t.append(h["together_accuracy"]); a.append(h["applied_accuracy"]); s.append(h["solved_accuracy"])
            sec.append(h["apply_seconds_per_shape"]); desc.append(h["descriptor_seconds_per_shape"])
        mt, ma = sum(t) / len(t), sum(a) / len(a)
        diffs.append(ma - mt); together_all.append(mt); applied_all.append(ma)
        out.append(f"| {c} | " + " | ".join(cells) + f" | {pct(mt)} | {pct(ma)} | {100 * (ma - mt):+.1f} | "
                   f"{pct(sum(s) / len(s))} | {sum(sec) / len(sec):.2f} | {sum(desc) / len(desc):.2f} |")
    if diffs:
        out.append(f"| **mean** | " + " | ".join("" for _ in range(2 * len(runs))) +
                   f" | {pct(sum(together_all) / len(diffs))} | {pct(sum(applied_all) / len(diffs))} | "
                   f"{100 * sum(diffs) / len(diffs):+.1f} | | | |")
        within = sum(abs(d) <= 0.03 for d in diffs)
        out += ["", f"Within 3 points (mean over the seeds): {within} of {len(diffs)} categories."]
    return out


def seeds_table(paths, command):
    runs = []
    for path in paths:
        runs.append({r["category"]: r for r in (json.loads(line) for line in open(path) if line.strip())})
    categories = list(runs[0]) if runs else []
    out = ["", "## Seeds", "",
           "The defaults at each seed: every randomized step (the patches' seeds, k-means, the restarts) draws",
           "from it. The range is the highest accuracy less the lowest; 'missing' counts, over the seeds, the",
           "clusters that end with less than half the area of the category's smallest ground-truth part.", "",
           f"- command: `{command}`, seeds 1 to {len(runs)}", "",
           "| category | " + " | ".join(f"seed {i + 1} %" for i in range(len(runs))) + " | mean % | range | missing |",
           "|---|" + "---:|" * (len(runs) + 3)]
    means, ranges, seed_means = [], [], [[] for _ in runs]
    for c in categories:
        acc = [run[c]["accuracy"] for run in runs if c in run]
        for i, run in enumerate(runs):
            if c in run:
                seed_means[i].append(run[c]["accuracy"])
        missing = sum(run[c].get("parts_missing", 0) for run in runs if c in run)
        m, r = sum(acc) / len(acc), max(acc) - min(acc)
        means.append(m); ranges.append(r)
        out.append(f"| {c} | " + " | ".join(pct(run[c]["accuracy"]) if c in run else "-" for run in runs) +
                   f" | {pct(m)} | {100 * r:.1f} | {missing} |")
    if means:
        out.append("| **mean** | " + " | ".join(f"{pct(sum(v) / len(v))}" for v in seed_means) +
                   f" | **{pct(sum(means) / len(means))}** | {100 * max(ranges):.1f} (largest) | |")
        within = sum(r <= 0.03 for r in ranges)
        out += ["", f"Range at most 3 points: {within} of {len(ranges)} categories."]
    return out


GUIDED_SECTION = "## Guided co-segmentation (`coseg run --labeled`)"
PROTOCOLS = {"1": "one labeled shape", "3": "three labeled shapes", "strokes": "strokes on one shape"}
DEVELOPMENT = {"Airplane", "Ant", "Armadillo", "Bust", "Chair", "Cup", "Hand", "Octopus", "Plier", "Teddy"}


def guided_table(path, command, unsupervised):
    """The guided section: `unsupervised` maps a category to its accuracy (fraction) or is empty."""
    runs = [json.loads(line) for line in open(path) if line.strip()]
    protocols = [p for p in PROTOCOLS if any(r["protocol"] == p for r in runs)]
    by = {(r["category"], r["protocol"]): r for r in runs}
    categories = list(dict.fromkeys(r["category"] for r in runs))
    out = ["", GUIDED_SECTION, "",
           "The user's parts from labeled shapes (docs/guided.md). Per category, the mean accuracy (Eq. 8 by part",
           "name, no mapping) on the other shapes over the protocol's 5 choices of labeled shapes, and its range",
           "(lowest to highest); a true part the labeled shapes lack counts as wrong. Seconds: a whole guided run",
           "with a cold and with a warm descriptor cache. The unsupervised column is the first table's (one",
           "mapping for the set); Kalogerakis et al. 2010, supervised on 19 labeled shapes, report 93.8% on the PSB.",
           "Categories marked * were held out of the design.", "",
           f"- command: `{command}`", "",
           "| category | " + " | ".join(f"{PROTOCOLS[p]} % | range" for p in protocols) +
           " | unsupervised % | Rand index error % (humans, one shape) | cold s | warm s | parts the labels lack |",
           "|---|" + "---:|---:|" * len(protocols) + "---:|---:|---:|---:|---|"]
    sums = {p: [] for p in protocols}
    held = {p: [] for p in protocols}
    for c in categories:
        cells = []
        for p in protocols:
            r = by.get((c, p))
            if r is None:
                cells += ["-", "-"]
                continue
            sums[p].append(r["accuracy"])
            if c not in DEVELOPMENT:
                held[p].append(r["accuracy"])
            cells += [pct(r["accuracy"]), f"{pct(r['accuracy_min'])}-{pct(r['accuracy_max'])}"]
        first = next((by[(c, p)] for p in protocols if (c, p) in by), None)
        one = by.get((c, "1"))
        missing = sorted({m for p in protocols if (c, p) in by for m in by[(c, p)]["parts_missing_from_labels"]})
        u = unsupervised.get(c)
        out.append(f"| {c}{'' if c in DEVELOPMENT else '*'} | " + " | ".join(cells) +
                   f" | {'-' if u is None else pct(u)} | {pct(one.get('human_rand_index_error')) if one else '-'} | "
                   f"{first['seconds_cold']:.1f} | {first['seconds_warm']:.1f} | {' '.join(missing)} |")
    if categories:
        us = [unsupervised[c] for c in categories if c in unsupervised]
        cells = []
        for v in sums.values():
            cells += [f"**{pct(sum(v) / len(v))}**" if v else "-", ""]
        out.append("| **mean** | " + " | ".join(cells) + f" | {pct(sum(us) / len(us)) if us else '-'} | | | | |")
        dev = {p: [by[(c, p)]["accuracy"] for c in categories if c in DEVELOPMENT and (c, p) in by] for p in protocols}
        out += ["", "Development categories / held out: " + "; ".join(
            f"{PROTOCOLS[p]} {pct(sum(dev[p]) / len(dev[p])) if dev[p] else '-'}% / "
            f"{pct(sum(held[p]) / len(held[p])) if held[p] else '-'}%" for p in protocols) + "."]
    return out


def unsupervised_from(markdown):
    """The accuracies of the first table of an earlier BENCHMARKS.md, by category."""
    acc, header = {}, None
    for line in markdown.split("\n"):
        if line.startswith("| category |") and header is None:
            header = [h.strip() for h in line.strip("|").split("|")]
            continue
        if header is not None:
            if not line.startswith("|"):
                break
            cells = [c.strip() for c in line.strip("|").split("|")]
            if cells[0].startswith("---") or cells[0].startswith("**"):
                continue
            acc[cells[0]] = float(cells[header.index("accuracy %")]) / 100
    return acc


LABEL_SECTION = "## The labeling page (`coseg label`)"


def label_table(path, command):
    rows = [json.loads(line) for line in open(path) if line.strip()]
    out = ["", LABEL_SECTION, "",
           "scripts/bench-label.py: the page in headless Chromium (software WebGL, SwiftShader, 1280 x 800, 2 cores),",
           "served by `coseg label`. The load runs from navigation until every shape of the first page is drawn",
           "(fresh tabs); a stroke from the pointer event to the frame that shows its faces (short strokes on the",
           "first shape). Targets: load under 5 s, a stroke under 50 ms.", "",
           f"- command: `{command}`", "",
           "| family | shapes | drawn | faces | load ms (min / median / max) | stroke ms (min / median / max) |",
           "|---|---:|---:|---:|---:|---:|"]
    for r in rows:
        ld, st = r["load_ms"], r["stroke_ms"]
        out.append(f"| {r['family']} | {r['shapes']} | {r['shapes_drawn']} | {r['faces']:,} | "
                   f"{ld['min']:,.0f} / {ld['median']:,.0f} / {ld['max']:,.0f} | "
                   f"{st['min']:.1f} / {st['median']:.1f} / {st['max']:.1f} |")
    return out


MPI_SECTION = "## Past one machine (`coseg-mpi`)"


def mpi_table(path, command):
    rows = [json.loads(line) for line in open(path) if line.strip()]
    out = ["", MPI_SECTION, "",
           "scripts/bench-scale-mpi.py: synthetic animal families, `-k 4`, the defaults, no descriptor cache, on one",
           "machine of 2 cores; the plain coseg on 2 threads, coseg-mpi under mpirun on loopback (4 ranks",
           "oversubscribed). Every coseg-mpi run wrote the plain run's .seg files, byte for byte, but those marked",
           "'(weak scaling)', which have no plain run beside them. Peak memory per rank (VmHWM); 'in per pass'",
           "the bytes a rank received by the refinement's shares (labels, samples, cluster models) per pass,",
           "against the meshes' vertex and face bytes.", "",
           f"- command: `{command}`", "",
           "| shapes | faces | tool | ranks x threads | wall s | descriptors s | patches s | initial s | refine s | "
           "largest rank MiB | MB in per pass | % of meshes |",
           "|---:|---:|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|"]
    for r in rows:
        st = r["stage_seconds"]
        per_pass = max(r.get("bytes_in_per_pass") or [0])
        tool = r["tool"] + ("" if r.get("labels_checked", True) else " (weak scaling)")
        out.append(f"| {r['shapes']} | {r['faces_per_shape']} | {tool} | {r['ranks']} x {r['threads']} | "
                   f"{r['wall_seconds']:.1f} | {st['descriptors']:.1f} | {st['patches']:.1f} | {st['initial']:.1f} | "
                   f"{st['refine']:.1f} | {max(r['peak_rss_mib']):.0f} | "
                   f"{per_pass / 1e6:.2f} | {100 * per_pass / r['mesh_bytes']:.2f} |" if r["tool"] == "coseg-mpi" else
                   f"| {r['shapes']} | {r['faces_per_shape']} | {r['tool']} | 1 x {r['threads']} | {r['wall_seconds']:.1f} | "
                   f"{st['descriptors']:.1f} | {st['patches']:.1f} | {st['initial']:.1f} | {st['refine']:.1f} | "
                   f"{max(r['peak_rss_mib']):.0f} | - | - |")
    return out


OBJECTIVE_SECTION = "## The objective: the truth against our labels"


def objective_table(paths, command):
    """Per category, for each run of `coseg bench --objective` (today's
    defaults first, then e.g. --preset paper): the objective per face of the
    truth and of the run's labels, which is lower, and where a run from the
    truth ends."""
    runs = [(name, {r["category"]: r for r in (json.loads(line) for line in open(path) if line.strip())
                    if r.get("objective")}) for name, path in paths]
    categories = list(runs[0][1]) if runs else []
    out = ["", OBJECTIVE_SECTION, "",
           "Does the objective the refinement lowers prefer the truth? `coseg bench --objective` fits the",
           "refinement's cluster models to a labeling and sums Eq. 5 of it (with the label context where the",
           "options use it, as the last pass does), per face: for the truth, mapped one to one to the run's",
           "clusters, and for the run's final labels (lower is better). 'from truth' is a refinement started",
           "from the mapped truth: the objective where it ends, and its accuracy. 'ours' is the run's. Where",
           "'truth better' is no, the objective prefers our labels to the truth; where 'basin better' is yes,",
           "the run from the truth ends lower than ours: a better minimum that our search does not find.",
           "'part' is partLevelObjective (refine.hpp), a term the refinement does not have yet: the parts' place",
           "and size in their shapes, one Gaussian per cluster across the set, cross-fitted; 'yes' where it",
           "scores the truth lower than our labels.", "",
           "- command: `" + command + "`", ""]
    out.append("| category | " + " | ".join(f"{n}: truth | {n}: ours | {n}: from truth | {n}: truth better | "
                                          f"{n}: basin better | {n}: from truth % | {n}: ours % | {n}: part: truth better" for n, _ in runs) + " |")
    out.append("|---|" + "---:|" * 8 * len(runs))
    for c in categories:
        cells = []
        for _, run in runs:
            r = run.get(c)
            if not r:
                cells += ["-"] * 8
                continue
            o = r["objective"]
            cells += [f"{o['truth'] / o['faces']:.4f}", f"{o['run'] / o['faces']:.4f}", f"{o['from_truth'] / o['faces']:.4f}",
                      "yes" if o["truth_better"] else "no", "yes" if o["from_truth"] < o["run"] else "no",
                      pct(o["from_truth_accuracy"]), pct(r["accuracy"]),
                      ("yes" if o["part_truth"] < o["part_run"] else "no") if o.get("part_truth") is not None else "-"]
        out.append(f"| {c} | " + " | ".join(cells) + " |")
    cells = []
    for _, run in runs:
        rs = list(run.values())
        n = max(1, len(rs))
        cells += ["", "", "", f"**{sum(r['objective']['truth_better'] for r in rs)} of {len(rs)}**",
                  f"**{sum(r['objective']['from_truth'] < r['objective']['run'] for r in rs)} of {len(rs)}**",
                  f"**{pct(sum(r['objective']['from_truth_accuracy'] for r in rs) / n)}**",
                  f"{pct(sum(r['accuracy'] for r in rs) / n)}",
                  f"**{sum(r['objective'].get('part_truth') is not None and r['objective']['part_truth'] < r['objective']['part_run'] for r in rs)} of {len(rs)}**"]
    out.append("| **all** | " + " | ".join(cells) + " |")
    return out


def splice_section(path, heading, lines):
    text = open(path).read()
    section = "\n".join(lines[1:]) + "\n"
    start = text.find(heading)
    if start < 0:
        text = text.rstrip("\n") + "\n\n" + section
    else:
        end = text.find("\n## ", start + 1)
        text = text[:start] + section + (text[end + 1:] if end >= 0 else "")
    open(path, "w").write(text)


def splice_guided(path, guided, command):
    splice_section(path, GUIDED_SECTION, guided_table(guided, command, unsupervised_from(open(path).read())))


def preset_paper_table(path, command, rows):
    paper_rows = [json.loads(line) for line in open(path) if line.strip()]
    base = {r["category"]: r for r in rows}
    out = ["", "## The paper's method as written (`--preset paper`)", "",
           "The published pipeline: AGD, CF, SDF and SC at the paper's weights in both stages, one global",
           "sigma in Eq. 3, GMMs of K = 3 components, no split-and-merge, no label context, no tightness",
           "prior, one run. Its stopping rule reads the ground truth (accuracy >= 0.9) and is left out.", "",
           f"- command: `{command}`", "",
           "| category | k | accuracy % (paper preset) | per shape % | initial % | accuracy % (defaults) |",
           "|---|---:|---:|---:|---:|---:|"]
    for r in paper_rows:
        b = base.get(r["category"])
        out.append(f"| {r['category']} | {r['clusters']} | {pct(r['accuracy'])} | {pct(r['accuracy_per_shape'])} | "
                   f"{pct(r['initial_accuracy'])} | {pct(b['accuracy']) if b else '-'} |")
    if paper_rows:
        n = len(paper_rows)
        b = [base[r["category"]]["accuracy"] for r in paper_rows if r["category"] in base]
        out.append(f"| **mean** | | **{pct(sum(r['accuracy'] for r in paper_rows) / n)}** | "
                   f"{pct(sum(r['accuracy_per_shape'] for r in paper_rows) / n)} | "
                   f"{pct(sum(r['initial_accuracy'] for r in paper_rows) / n)} | {pct(sum(b) / len(b)) if b else '-'} |")
    return out


def levels_table(path, command, merged_path):
    rows = [json.loads(line) for line in open(path) if line.strip()]
    merged = {}
    if merged_path:
        merged = {r["category"]: r for r in (json.loads(line) for line in open(merged_path) if line.strip())}
    out = ["", "## Two levels (`coseg run -k K1,K2`)", "",
           "Each category is run at its own labels' k; its coarser level, the fine clusters merged by",
           "`clusterHierarchy` to as many parts as `bench/paper-label-scheme.csv` leaves, is scored against",
           "the merged truth; beside it, a run made directly at that k (the table above).", "",
           f"- command: `{command}`", "",
           "| category | k fine | accuracy % fine | k coarse | accuracy % coarse (merged from fine) | accuracy % direct run at k coarse |",
           "|---|---:|---:|---:|---:|---:|"]
    for r in rows:
        co = r.get("coarse")
        if not co:
            continue
        m = merged.get(r["category"])
        out.append(f"| {r['category']} | {r['clusters']} | {pct(r['accuracy'])} | {co['clusters']} | {pct(co['accuracy'])} | "
                   f"{pct(m['accuracy']) if m else '-'} |")
    return out


def main():
    scale = None
    held_out = levels = None
    commit = None
    seeds = preset_paper = held_out_commit = None
    guided = None
    while len(sys.argv) > 2 and sys.argv[1] in ("--scale", "--held-out", "--levels", "--commit", "--seeds",
                                                "--preset-paper", "--held-out-commit", "--guided", "--label", "--mpi",
                                                "--objective"):
        if sys.argv[1] == "--commit":  # the commit BENCH.jsonl was measured at, when not HEAD
            commit = sys.argv[2]
            del sys.argv[1:3]
        elif sys.argv[1] == "--scale":
            scale = sys.argv[2]
            del sys.argv[1:3]
        elif sys.argv[1] == "--held-out-commit":  # where those runs predate BENCH.jsonl's commit
            held_out_commit = sys.argv[2]
            del sys.argv[1:3]
        elif sys.argv[1] == "--seeds":
            seeds = (sys.argv[2].split(","), sys.argv[3])
            del sys.argv[1:4]
        elif sys.argv[1] == "--preset-paper":
            preset_paper = (sys.argv[2], sys.argv[3])
            del sys.argv[1:4]
        elif sys.argv[1] == "--guided":
            guided = (sys.argv[2], sys.argv[3])
            del sys.argv[1:4]
            if len(sys.argv) == 3 and sys.argv[1] == "--into":
                return splice_guided(sys.argv[2], guided[0], guided[1])
        elif sys.argv[1] == "--label":
            label = (sys.argv[2], sys.argv[3])
            del sys.argv[1:4]
            if len(sys.argv) == 3 and sys.argv[1] == "--into":
                return splice_section(sys.argv[2], LABEL_SECTION, label_table(*label))
            sys.exit("--label goes with --into BENCHMARKS.md")
        elif sys.argv[1] == "--mpi":
            mpi = (sys.argv[2], sys.argv[3])
            del sys.argv[1:4]
            if len(sys.argv) == 3 and sys.argv[1] == "--into":
                return splice_section(sys.argv[2], MPI_SECTION, mpi_table(*mpi))
            sys.exit("--mpi goes with --into BENCHMARKS.md")
        elif sys.argv[1] == "--objective":
            names = sys.argv[2].split(",")
            files = sys.argv[3].split(",")
            command = sys.argv[4]
            del sys.argv[1:5]
            if len(sys.argv) == 3 and sys.argv[1] == "--into" and len(names) == len(files):
                return splice_section(sys.argv[2], OBJECTIVE_SECTION, objective_table(list(zip(names, files)), command))
            sys.exit("--objective NAMES FILES COMMAND goes with --into BENCHMARKS.md (as many names as files)")
        elif sys.argv[1] == "--held-out":
            held_out = (sys.argv[2].split(","), sys.argv[3])
            del sys.argv[1:4]
        else:
            levels = (sys.argv[2], sys.argv[3])
            del sys.argv[1:4]
    if len(sys.argv) not in (4, 6):
        sys.exit(__doc__)
    rows = [json.loads(line) for line in open(sys.argv[1]) if line.strip()]
    paper = {}
    with open(sys.argv[2]) as f:
        for r in csv.DictReader(f):
            paper[r["category"]] = float(r["accuracy_percent"])
    try:
        head = subprocess.run(["git", "rev-parse", "--short", "HEAD"], capture_output=True, text=True).stdout.strip()
    except OSError:
        head = ""
    commit = commit or head
    out = ["# Benchmarks", "",
           "Written by `scripts/benchmarks-md.py` from the JSON Lines of `coseg bench`; do not edit by hand.", "",
           f"- command: `{sys.argv[3]}`",
           f"- machine: {machine()}",
           f"- commit: {commit or 'unknown'}", "",
           "Accuracy is the paper's Eq. 8 (area-weighted fraction of correctly labeled faces) with one",
           "label mapping for the whole category, averaged over its shapes; 'per shape' maps each shape",
           "separately. k is the number of ground-truth labels in the category; one fixed set of defaults;",
           "'used' is the number of clusters that hold at least 0.1% of the area at the end (the refinement can empty one);",
           "'missing' the clusters that end with less than half the area of the category's smallest ground-truth part.", "",
           "| category | shapes | faces | k | used | missing | accuracy % | per shape % | Rand index error % (semantic labels) | initial % | seconds | peak MiB | paper % |",
           "|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|"]
    for r in rows:
        p = paper.get(r["category"])
        out.append(f"| {r['category']} | {r['shapes']} | {r['faces']:.0f} | {r['clusters']} | {r.get('clusters_used', '-')} | "
                   f"{r.get('parts_missing', '-')} | "
                   f"{pct(r['accuracy'])} | {pct(r['accuracy_per_shape'])} | {pct(r['rand_index_error'])} | {pct(r['initial_accuracy'])} | "
                   f"{r['seconds']:.1f} | {r['peak_rss_mib']:.0f} | {'-' if p is None else f'{p:.1f}'} |")
    if rows:
        n = len(rows)
        mean = lambda key: sum(r[key] for r in rows if r[key] is not None) / max(1, sum(r[key] is not None for r in rows))
        ps = [paper[r["category"]] for r in rows if r["category"] in paper]
        out.append(f"| **mean** | {sum(r['shapes'] for r in rows)} | {mean('faces'):.0f} | | | "
                   f"{sum(r.get('parts_missing', 0) for r in rows)} | **{pct(mean('accuracy'))}** | "
                   f"{pct(mean('accuracy_per_shape'))} | {pct(mean('rand_index_error'))} | {pct(mean('initial_accuracy'))} | "
                   f"{mean('seconds'):.1f} | {max(r['peak_rss_mib'] for r in rows):.0f} | "
                   f"{(sum(ps) / len(ps)) if ps else 0:.1f} |")
        out.append("")
        out.append(f"{n} categories. The paper reports 90.5% mean accuracy over these 15 categories "
                   "(91.6% over its 23) and about 8 minutes per 20-shape category on a 2010 dual-core CPU.")
    if preset_paper:
        out += preset_paper_table(preset_paper[0], preset_paper[1], rows)
    if seeds:
        out += seeds_table(seeds[0], seeds[1])
    out += stage_table(rows)
    if scale:
        out += scale_table(scale)
    out += human_table(rows)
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
    if levels:
        out += levels_table(levels[0], levels[1], sys.argv[4] if len(sys.argv) == 6 else None)
    if held_out:
        out += held_out_table(held_out[0], held_out[1], held_out_commit)
    if guided:
        out += guided_table(guided[0], guided[1], {r["category"]: r["accuracy"] for r in rows})
    print("\n".join(out))


if __name__ == "__main__":
    main()
