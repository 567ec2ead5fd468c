#!/usr/bin/env bash
# Installs every dependency of oakink from Debian packages. Idempotent; run as root.
# Skips the network entirely when everything is already installed.
set -euo pipefail
PKGS=(
  build-essential cmake pkg-config git
  libeigen3-dev          # dense linear algebra everywhere (meshes, hand layer, solvers)
  libyaml-cpp-dev        # OpenCV-style YAML of EasyMocap camera files (annotate)
  libbullet-dev          # rigid-body simulation (simulation displacement metric)
  libsqlite3-dev         # the knowledge repository store
  nlohmann-json3-dev     # JSON input/output
  libcli11-dev           # command-line parsing
  libstb-dev             # PNG writing (stb_image_write)
  libpng-dev             # 16-bit depth PNGs in millimetres (image export; stb writes 8 bits only)
  libnanoflann-dev       # k-d tree nearest neighbours
  libtorch-dev           # DeepSDF shape models for Tink (learn), generation networks (gen); CPU
  zlib1g-dev             # deflated .npz members (gen: a user's bps.npz)
  libopenblas0-pthread   # the BLAS libtorch calls (4-8x faster than Debian's default ATLAS)
  libgtest-dev libgmock-dev  # tests
  libbenchmark-dev       # benchmarks
  python3 python3-numpy python3-scipy  # only to generate pickle test fixtures
  python3-torch          # only in tests: the PyTorch reference forward pass of the gen networks
  pybind11-dev python3-pybind11 python3-dev  # the Python module oakink (python/)
  python3-pytest         # the Python module's tests
  slurm-wlm munge        # only in tests: a one-node Slurm cluster for `oakink slurm` (tests/cluster)
  libcpp-httplib-dev     # the HTTP server of `oakink serve` (serve)
  chromium               # only in tests: the viewer tested in a real browser, headless (tests/serve)
)
# Node.js and npm install the web app's packages (three.js; puppeteer-core for the browser
# tests): Debian's nodejs + npm unless a node with npm is already on the PATH.
if ! command -v npm >/dev/null 2>&1; then PKGS+=(nodejs npm); fi
missing=()
for p in "${PKGS[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
# The web app's npm packages (src/oakink/serve/web/package-lock.json), installed with `npm ci`
# when node_modules is missing or older than the lock file. Nothing of them is committed.
web_packages() {
  local web
  web="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)/src/oakink/serve/web"
  if [[ ! -f "$web/node_modules/.package-lock.json" || "$web/package-lock.json" -nt "$web/node_modules/.package-lock.json" ]]; then
    echo "setup: npm ci in $web"
    (cd "$web" && npm ci --no-audit --no-fund --loglevel=error)
  fi
}
if ((${#missing[@]} == 0)); then
  echo "setup: all ${#PKGS[@]} Debian dependencies are installed"
  web_packages
  exit 0
fi
if [[ $(id -u) -ne 0 ]]; then
  echo "setup: missing packages (${missing[*]}); run this script as root" >&2
  exit 1
fi
echo "setup: installing ${missing[*]}"
apt-get update
DEBIAN_FRONTEND=noninteractive apt-get install -y --no-install-recommends "${missing[@]}"
web_packages
