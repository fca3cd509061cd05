#!/bin/sh
# SPDX-License-Identifier: GPL-3.0-or-later
# The installed package as a user meets it: `cmake --install` into a fresh
# prefix, a project that finds it with find_package(coseg) and links
# coseg::core, labels equal to the installed tool's, and the installed
# Python module imported by Debian's python3 from lib/python3/dist-packages.
#   run.sh BUILD_DIR SOURCE_DIR WORK_DIR [PYTHON]
set -eu
build=$1 source=$2 work=$3 python=${4:-}
rm -rf "$work"
mkdir -p "$work"
work=$(cd "$work" && pwd)
prefix=$work/prefix
step() {  # step LOG COMMAND...: runs it, and shows its log if it fails
  log=$work/$1
  shift
  "$@" >"$log" 2>&1 || { cat "$log"; echo "consumer test: failed: $*"; exit 1; }
}
step install.log cmake --install "$build" --prefix "$prefix"
step configure.log cmake -S "$source/tests/consumer" -B "$work/build" -G Ninja -DCMAKE_BUILD_TYPE=Release \
  -DCMAKE_PREFIX_PATH="$prefix"
step build.log cmake --build "$work/build"
"$prefix/bin/coseg" -q demo --kind table -n 2 -o "$work/demo"
"$prefix/bin/coseg" -q run "$work/demo/table_00.off" "$work/demo/table_01.off" -k 2 --seed 1 --no-cache -o "$work/run"
"$work/build/consumer" "$work/run" 2 1 "$work/demo/table_00.off" "$work/demo/table_01.off"
if [ -n "$python" ]; then
  site=$prefix/lib/python3/dist-packages
  PYTHONPATH=$site "$python" -c '
import sys, coseg
assert coseg.__file__.startswith(sys.argv[1]), coseg.__file__
V, F = coseg.load_mesh(sys.argv[2])
print("consumer: python3 imports coseg", coseg.__version__, "from", coseg.__file__, "and reads", F.shape[0], "faces")
' "$site" "$work/demo/table_00.off"
fi
