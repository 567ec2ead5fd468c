#!/usr/bin/env bash
# Runs one libFuzzer target of fuzz/ for SECONDS (default 60), e.g.
#   scripts/fuzz.sh pickle 1200
# Targets: pickle obj ply hand_json oakhand npy capture sidecar (or "all", one after another).
# Builds build-fuzz/ with clang (every module under ASan + UBSan with libFuzzer's coverage),
# seeds the corpus from the test fixtures and from files the program writes (the open hand as
# pickles, .oakhand and PLY; small OBJ / PLY / JSON / npy written here), then fuzzes with the
# corpus in build-fuzz/corpus/TARGET (kept between runs). A crash, leak, timeout or
# out-of-memory input lands in build-fuzz/findings/TARGET/ and the script exits non-zero;
# every finding becomes a regression test (tests/*/fixtures/fuzz/) and a fix.
# Needs Debian's clang and libclang-rt-14-dev (apt-get install clang libclang-rt-14-dev);
# the seeds need the program (build/oakink) and python3-numpy; without them fewer seeds.
set -euo pipefail
target="${1:?usage: scripts/fuzz.sh TARGET [SECONDS] (pickle obj ply hand_json oakhand npy capture sidecar all)}"
seconds="${2:-60}"
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
build="${OAKINK_FUZZ_BUILD:-$root/build-fuzz}"
targets=(pickle obj ply hand_json oakhand npy capture sidecar)
if [[ "$target" == all ]]; then
  status=0
  for t in "${targets[@]}"; do "$0" "$t" "$seconds" || status=1; done
  exit $status
fi
if [[ ! " ${targets[*]} " == *" $target "* ]]; then
  echo "fuzz.sh: unknown target '$target' (${targets[*]} all)" >&2
  exit 2
fi
for tool in clang clang++; do
  command -v "$tool" >/dev/null || { echo "fuzz.sh: $tool is missing (apt-get install clang libclang-rt-14-dev)" >&2; exit 2; }
done

if [[ ! -f "$build/build.ninja" ]]; then
  CC=clang CXX=clang++ cmake -S "$root" -B "$build" -G Ninja -DOAKINK_FUZZ=ON -DCMAKE_BUILD_TYPE=RelWithDebInfo \
    -DOAKINK_BUILD_TESTS=OFF -DOAKINK_BUILD_BENCH=OFF -DOAKINK_BUILD_PYTHON=OFF >/dev/null
fi
cmake --build "$build" --target "fuzz_$target" -- -j2 >/dev/null

# ---- seeds
seeds="$build/seeds/$target"
rm -rf "$seeds"
mkdir -p "$seeds"
exe="$root/build/oakink"
py=python3
[[ -x /usr/bin/python3 ]] && py=/usr/bin/python3  # Debian's, with python3-numpy
hand="$build/seeds/open-hand"
if [[ -x "$exe" && ! -d "$hand" ]]; then "$exe" hand export-open --out "$hand" >/dev/null || rm -rf "$hand"; fi
copy() { for f in "$@"; do [[ -f "$f" ]] && cp "$f" "$seeds/$(basename "$f")"; done; return 0; }
prefixed() {  # prefixed BYTE FILE...: each file behind one selector byte
  local byte="$1"; shift
  for f in "$@"; do [[ -f "$f" ]] && { printf "\\x$byte"; cat "$f"; } > "$seeds/$byte-$(basename "$f")"; done
  return 0
}
case "$target" in
  pickle) copy "$root"/tests/hand/fixtures/*.pkl "$hand"/*.pkl ;;
  oakhand) copy "$hand"/*.oakhand ;;
  ply)
    copy "$hand"/*.ply
    printf 'ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\nproperty int label\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n0 0 0 0\n1 0 0 0\n0 1 0 1\n3 0 1 2\n' > "$seeds/tri.ply"
    ;;
  obj)
    printf 'v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nvt 0 0\nvn 0 0 1\nf 1/1/1 2/1/1 3/1/1 4/1/1\nf -1 -2 -3\n' > "$seeds/quad.obj"
    printf '# cube\no cube\nv -1 -1 -1\nv 1 -1 -1\nv 1 1 -1\nv -1 1 -1\nv -1 -1 1\nv 1 -1 1\nv 1 1 1\nv -1 1 1\ng a\nf 1 3 2\nf 1 4 3\ng b\nf 5 6 7\nf 5 7 8\nf 1 2 6\nf 1 6 5\nf 2 3 7\nf 2 7 6\nf 3 4 8\nf 3 8 7\nf 4 1 5\nf 4 5 8\n' > "$seeds/cube.obj"
    ;;
  hand_json)
    "$py" - "$seeds" <<'EOF'
import json, sys
d = sys.argv[1]
json.dump({"pose": [0.1] * 48, "shape": [0.5] * 10, "tsl": [0, 0.1, 0.3]}, open(f"{d}/pose.json", "w"))
json.dump([{"pose": [[0.0, 0.1, 0.2]] * 16, "flat_hand_mean": False}, {"pca": [0.3] * 6, "root": [0, 0, 1]}], open(f"{d}/list.json", "w"))
json.dump({"quat": [1, 0, 0, 0] * 16, "tsl": [0, 0, 0]}, open(f"{d}/quat.json", "w"))
EOF
    ;;
  npy)
    if "$py" -c "import numpy" 2>/dev/null; then
      "$py" - "$seeds" <<'EOF'
import numpy as np, sys, os
d = sys.argv[1]
def with_byte(b, path, out):
    data = open(path, "rb").read(); os.remove(path); open(out, "wb").write(bytes([b]) + data)
np.save(f"{d}/a.npy", np.arange(12, dtype="<f8").reshape(3, 4)); with_byte(1, f"{d}/a.npy", f"{d}/1-f8.npy")
np.save(f"{d}/b.npy", np.ones((2, 3), dtype="<f4", order="F")); with_byte(1, f"{d}/b.npy", f"{d}/1-f4F.npy")
np.savez(f"{d}/c.npz", basis=np.zeros((4, 3))); with_byte(0, f"{d}/c.npz", f"{d}/0-stored.npz")
np.savez_compressed(f"{d}/e.npz", basis=np.eye(3), other=np.arange(5)); with_byte(0, f"{d}/e.npz", f"{d}/0-deflated.npz")
EOF
    fi
    ;;
  capture)
    fx="$root/tests/annotate/fixtures"
    printf '{"cameras": [{"name": "cam0", "K": [[600, 0, 424], [0, 600, 240], [0, 0, 1]], "dist": [0.01, 0, 0, 0, 0], "T_cam_world": [[1, 0, 0, 0], [0, 1, 0, 0], [0, 0, 1, 0.5], [0, 0, 0, 1]], "width": 848, "height": 480}]}' > "$build/seeds/cameras.json"
    prefixed 00 "$build/seeds/cameras.json"
    { printf '\x01'; cat "$fx/easymocap/intri.yml" "$fx/easymocap/extri.yml"; } > "$seeds/01-easymocap.yml"
    prefixed 02 "$fx"/openpose*.json "$fx"/coco_wholebody.json "$fx"/plain*.json
    prefixed 03 "$fx"/openpose.json
    prefixed 04 "$fx"/markers.json
    prefixed 05 "$fx"/*.csv
    ;;
  sidecar)
    printf '{"category": "mug", "name": "my mug", "parts": [{"name": "body", "label": 0, "phrases": ["contain sth"]}, {"name": "handle", "label": 1, "phrases": ["held by hand"]}]}' > "$seeds/mug.json"
    printf '{"category": "knife", "scale": 0.001, "parts": [{"name": "blade", "label": 0, "phrases": ["cut sth"]}]}' > "$seeds/knife.json"
    ;;
esac

corpus="$build/corpus/$target"
findings="$build/findings/$target"
mkdir -p "$corpus" "$findings"
log="$build/fuzz-$target.log"
echo "fuzz.sh: fuzz_$target for $seconds s, $(ls "$seeds" | wc -l) seeds, corpus $corpus ($(ls "$corpus" | wc -l) inputs)"
export UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1
export ASAN_OPTIONS=detect_leaks=1:allocator_may_return_null=1
set +e
started=$(date +%s)
"$build/fuzz/fuzz_$target" -max_total_time="$seconds" -rss_limit_mb=2048 -timeout=20 -max_len=65536 \
  -print_final_stats=1 -artifact_prefix="$findings/" "$corpus" "$seeds" >"$log" 2>&1
status=$?
elapsed=$(( $(date +%s) - started ))
set -e
runs=$(grep -o 'stat::number_of_executed_units: *[0-9]*' "$log" | grep -o '[0-9]*$' || echo "?")
cov=$(grep -o 'cov: [0-9]*' "$log" | tail -1 | grep -o '[0-9]*' || echo "?")
ft=$(grep -o 'ft: [0-9]*' "$log" | tail -1 | grep -o '[0-9]*' || echo "?")
found=$(ls "$findings" | wc -l)
echo "fuzz.sh: fuzz_$target: $runs executions in $elapsed s (of $seconds), coverage $cov edges ($ft features), corpus $(ls "$corpus" | wc -l) inputs, findings $found (log $log)"
if [[ $status -ne 0 || $found -gt 0 ]]; then
  grep -m5 -E "ERROR: |SUMMARY: |runtime error" "$log" >&2 || true
  exit 1
fi
