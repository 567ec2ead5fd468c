#!/bin/sh
# The five YCB scans of ../shared/data/ycb through the whole pipeline (issue 18): each joins
# its category's procedural objects, gets its parts by label transfer, grasps synthesised on
# it and the transfers of the category's source grasps; the report's quality table has rows
# for the scans. Usage: scripts/build_ycb_repo.sh [REPO_DIR] [more build-repo options]
# (REPO_DIR default /tmp/oakink-ycb-repo; OAKINK=path/to/oakink, YCB_DIR=folder override).
set -eu
root=$(cd "$(dirname "$0")/.." && pwd)
ycb=${YCB_DIR:-$root/../shared/data/ycb}
repo=${1:-/tmp/oakink-ycb-repo}
[ $# -gt 0 ] && shift
exe=${OAKINK:-$root/build/oakink}
if [ ! -d "$ycb" ]; then
  echo "no YCB scans at $ycb (set YCB_DIR)" >&2
  exit 2
fi
exec "$exe" build-repo --repo "$repo" --objects-from "$ycb" \
  --scan-category "011_banana=banana,003_cracker_box=box,006_mustard_bottle=cylinder bottle" \
  --scan-category "035_power_drill=drill,005_tomato_soup_can=can" "$@"
