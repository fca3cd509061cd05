#!/usr/bin/env bash
# Unpacks the shared benchmark data into the build folder for the tests.
# usage: unpack-data.sh SHARED_DATA_DIR DEST [HUMAN_DEST]
# DEST gets the labeled categories (DEST/<Category>/); HUMAN_DEST, if given,
# the benchmark's human segmentations (HUMAN_DEST/<id>/<id>_<n>.seg), marked
# complete by HUMAN_DEST/.done. HUMAN_DEST must not be inside DEST, where
# every folder is a category.
# Where SHARED_DATA_DIR is absent (a user's checkout), says so and succeeds:
# the tests that need the data then skip.
set -euo pipefail
src=$1 dest=$2 human=${3:-}
if [ ! -x "$src/unpack-psb.sh" ] && [ ! -f "$src/unpack-psb.sh" ]; then
  echo "unpack-data: no shared data at $src; tests that need it will skip"
  exit 0
fi
# A lock, so that two runs at once (ctest -j) do not unpack over each other.
mkdir -p "$dest"
exec 9>"$dest/.lock"
flock 9
bash "$src/unpack-psb.sh" "$dest"
echo "unpack-data: $(ls -d "$dest"/*/ | wc -l) categories in $dest"
[ -n "$human" ] || exit 0
archive="$src/psb-human-segs.tar.zst"
if [ ! -f "$archive" ]; then
  echo "unpack-data: no $archive; tests that need the human segmentations will skip"
  exit 0
fi
if [ ! -f "$human/.done" ]; then
  # Unpacked beside the destination and moved into place whole.
  mkdir -p "$(dirname "$human")"
  tmp=$(mktemp -d "$(dirname "$human")/.unpack-human.XXXXXX")
  zstd -dc "$archive" | tar -x -C "$tmp"
  touch "$tmp/.done"
  rm -rf "$human"
  mv "$tmp" "$human"
fi
echo "unpack-data: human segmentations of $(ls "$human" | wc -l) meshes in $human"
