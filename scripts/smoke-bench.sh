#!/usr/bin/env bash
# CI's smoke benchmark: the first 6 shapes of two real categories, with the
# defaults; fails when the mean accuracy falls below the floor, or, with the
# benchmark's human segmentations, when the mean Rand index error against
# them (each label split into its connected pieces) rises above the ceiling,
# so that a change that breaks quality cannot land.
# usage: smoke-bench.sh COSEG PSB_DIR FLOOR [HUMAN_DIR CEILING]
# Exits 77 (ctest: skipped) where the benchmark data is absent. Where only
# the human segmentations are absent, says so and checks the accuracy alone.
set -euo pipefail
coseg=$1 psb=$2 floor=$3 human=${4:-} ceiling=${5:-1}
for c in Cup Teddy; do
  [ -f "$psb/$c/.done" ] || { echo "smoke-bench: no benchmark data in $psb (needs ../shared/data); skipped"; exit 77; }
done
human_flags=()
if [ -n "$human" ] && [ -f "$human/.done" ]; then
  human_flags=(--human "$human")
elif [ -n "$human" ]; then
  echo "smoke-bench: no human segmentations in $human (needs ../shared/data/psb-human-segs.tar.zst); not checked"
fi
out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT
"$coseg" -q bench "$psb" --categories Cup,Teddy --shapes 6 "${human_flags[@]}" --json "$out/smoke.jsonl"
python3 - "$out/smoke.jsonl" "$floor" "$ceiling" <<'PY'
import json, sys
rows = [json.loads(l) for l in open(sys.argv[1]) if l.strip()]
floor, ceiling = float(sys.argv[2]), float(sys.argv[3])
mean = sum(r["accuracy"] for r in rows) / len(rows)
human = [r["human_rand_index_error"] for r in rows if r.get("human_rand_index_error") is not None]
for r in rows:
    h = r.get("human_rand_index_error")
    extra = "" if h is None else f", human Rand index error {100*h:.1f}% (labels as they are {100*r['human_rand_index_error_labels']:.1f}%)"
    print(f"smoke-bench: {r['category']}: accuracy {100*r['accuracy']:.1f}%{extra}, {r['seconds']:.1f} s")
print(f"smoke-bench: mean accuracy {100*mean:.1f}% (floor {100*floor:.1f}%)")
ok = mean >= floor
if human:
    hmean = sum(human) / len(human)
    print(f"smoke-bench: mean human Rand index error {100*hmean:.1f}% (ceiling {100*ceiling:.1f}%)")
    ok = ok and hmean <= ceiling
sys.exit(0 if ok else 1)
PY
