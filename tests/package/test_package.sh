#!/bin/bash
# The installed packages (issue 15): `cmake --install` into a temporary prefix, an outside C++
# project built against it (find_package(oakink COMPONENTS hand geom)) and run, every module
# found without COMPONENTS, the installed Python package imported from outside the tree, and
# one version everywhere (program, C++ package, library, Python).
#   test_package.sh BUILD_DIR SOURCE_DIR PYTHON OAKINK_EXE
set -euo pipefail
build=$1 src=$2 py=$3 exe=$4
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
cmake --install "$build" --prefix "$tmp/prefix" > "$tmp/install.log"
cmake -S "$src/tests/package" -B "$tmp/user" -DCMAKE_PREFIX_PATH="$tmp/prefix" -DCMAKE_BUILD_TYPE=Release \
  -DWITH_ALL=ON > "$tmp/configure.log" || { cat "$tmp/configure.log"; exit 1; }
cmake --build "$tmp/user" -j2 > "$tmp/build.log" || { cat "$tmp/build.log"; exit 1; }
out=$("$tmp/user/hand_user")
echo "outside project: $out"
read -r _ package _ library _ vertices _ keypoints _ inside <<< "$out"
program=$("$exe" --version | grep -oE '[0-9]+\.[0-9]+\.[0-9]+' | head -1)
if [ "$py" = none ]; then
  echo "the Python module is not built (no pybind11): the installed Python package is not checked"
  pyver=$library
else
  pydir=$(find "$tmp/prefix" -path '*dist-packages/oakink/__init__.py' | head -1)
  [ -n "$pydir" ] || { echo "the Python package was not installed under $tmp/prefix"; exit 1; }
  site=$(dirname "$(dirname "$pydir")")
  pyver=$(cd "$tmp" && env -u PYTHONPATH PYTHONPATH="$site" "$py" -c \
    'import oakink, sys; assert oakink.__file__.startswith(sys.argv[1]), oakink.__file__; L = oakink.hand.HandLayer("open"); o = L([0.0] * 48); assert o.joints.shape == (1, 21, 3); print(oakink.__version__)' "$site")
fi
echo "versions: program $program, C++ package $package, library $library, Python $pyver"
[ "$program" = "$package" ] && [ "$package" = "$library" ] && [ "$library" = "$pyver" ] || { echo "versions differ"; exit 1; }
[ "$keypoints" = 21 ] && [ "$vertices" -gt 700 ] && [ "$inside" = 1 ] || { echo "unexpected output: $out"; exit 1; }
grep -q "oakink modules: core;geom" "$tmp/configure.log" || { echo "find_package(oakink) without COMPONENTS failed"; cat "$tmp/configure.log"; exit 1; }
echo "installed package OK"
