#!/usr/bin/env bash
# The seconds of a guided run (coseg run --labeled, the first shape labeled)
# against the unsupervised run of the same set, with a cold and with a warm
# descriptor cache, one after the other on this machine (docs/guided.md).
# usage: guided-time.sh COSEG DATA_DIR CATEGORY...
# Prints a Markdown table; the scratch folder is removed at the end.
set -euo pipefail
coseg=$1 data=$2
shift 2
scratch=$(mktemp -d)
trap 'rm -rf "$scratch"' EXIT
seconds() { local t0 t1; t0=$(date +%s.%N); "$@" >/dev/null; t1=$(date +%s.%N); echo "$t1 - $t0" | bc; }
echo "| category | k | unsupervised cold s | guided cold s | unsupervised warm s | guided warm s | guided / unsupervised (cold, warm) |"
echo "|---|---:|---:|---:|---:|---:|---:|"
for category in "$@"; do
  dir=$data/$category
  first=$(ls "$dir" | grep '_labels.txt$' | sort -V | head -n 1)
  mkdir -p "$scratch/labels-$category"
  cp "$dir/$first" "$scratch/labels-$category/"
  # k: the parts the truth names across the category, as coseg bench counts them.
  k=$(cat "$dir"/*_labels.txt | awk 'NR % 2 == 1' | sort -u | wc -l)
  # Each its own cache: empty for the cold run, as the cold run left it for the warm one.
  rm -rf "$scratch/cache-u" "$scratch/cache-g"
  for run in cold warm; do
    u=$(seconds "$coseg" run "$dir" -k "$k" -q -o "$scratch/out" --cache "$scratch/cache-u")
    g=$(seconds "$coseg" run "$dir" --labeled "$scratch/labels-$category" -q -o "$scratch/out" --cache "$scratch/cache-g")
    eval "u_$run=$u g_$run=$g"
  done
  printf '| %s | %s | %.1f | %.1f | %.1f | %.1f | %.2f, %.2f |\n' "$category" "$k" "$u_cold" "$g_cold" "$u_warm" "$g_warm" \
    "$(echo "$g_cold / $u_cold" | bc -l)" "$(echo "$g_warm / $u_warm" | bc -l)"
done
