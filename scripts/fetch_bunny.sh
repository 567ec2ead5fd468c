#!/usr/bin/env bash
# The Stanford bunny (npm package `bunny`, public domain, 1,839 vertices) as an OBJ in metres,
# for the out-of-domain test of the grasp generators (docs/gen.md section 14). Installed from
# npm into a temporary folder, never committed. Usage:
#   scripts/fetch_bunny.sh OUT.obj [HEIGHT_M]     (default height 0.12 m: graspable in one hand)
# The bunny's up axis (+y in the package) becomes +z, the repository's up; the mesh is centred
# on its bounding box with its lowest point at z = 0.
set -euo pipefail
out=${1:?usage: scripts/fetch_bunny.sh OUT.obj [HEIGHT_M]}
height=${2:-0.12}
command -v npm >/dev/null || { echo "fetch_bunny: npm is needed (apt-get install npm)" >&2; exit 1; }
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
(cd "$tmp" && npm install --silent --no-audit --no-fund bunny@1.0.1 >/dev/null)
node - "$tmp/node_modules/bunny" "$out" "$height" <<'JS'
const [pkg, out, height] = process.argv.slice(2);
const b = require(pkg);
const P = b.positions.map(([x, y, z]) => [x, -z, y]);  // y-up -> z-up (right-handed)
const lo = [0, 1, 2].map(k => Math.min(...P.map(p => p[k])));
const hi = [0, 1, 2].map(k => Math.max(...P.map(p => p[k])));
const s = Number(height) / (hi[2] - lo[2]);
const c = [0, 1].map(k => (lo[k] + hi[k]) / 2);
let t = `# Stanford bunny (npm bunny@1.0.1, public domain), metres, z up, height ${height} m\n`;
for (const p of P) t += `v ${((p[0] - c[0]) * s).toFixed(6)} ${((p[1] - c[1]) * s).toFixed(6)} ${((p[2] - lo[2]) * s).toFixed(6)}\n`;
for (const f of b.cells) t += `f ${f[0] + 1} ${f[1] + 1} ${f[2] + 1}\n`;
require('fs').writeFileSync(out, t);
console.log(`wrote ${out}: ${P.length} vertices, ${b.cells.length} faces, height ${height} m`);
JS
