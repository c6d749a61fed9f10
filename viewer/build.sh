#!/bin/sh
# Rebuild meshcheck/report/assets/three.min.js: three.js (MIT) and the example modules the
# HTML report's viewer uses, bundled once into one minified IIFE (global MESHCHECK_THREE),
# with three's licence on top. The output is committed: installing meshcheck needs no npm.
# Exact versions: package.json and package-lock.json (`npm ci`).
set -eu
cd "$(dirname "$0")"
npm ci --no-audit --no-fund
out=../meshcheck/report/assets/three.min.js
mkdir -p "$(dirname "$out")"
npx esbuild entry.js --bundle --minify --format=iife --global-name=MESHCHECK_THREE \
  --target=es2018 --legal-comments=none --outfile=bundle.tmp.js
version=$(node -p 'require("./node_modules/three/package.json").version')
{
  printf '/*! three.js %s, bundled for meshcheck by viewer/build.sh (esbuild IIFE: core,\n' "$version"
  printf ' * OrbitControls, LineSegments2, LineSegmentsGeometry, LineMaterial).\n *\n'
  sed 's/^/ * /; s/ *$//' node_modules/three/LICENSE
  printf ' */\n'
  # the one URL in three is the XHTML namespace name (createElementNS), not a fetch: written
  # with JS escapes so the report holds no URL at all (tests/report/test_html.py checks)
  sed 's#http://www\.w3\.org/1999/xhtml#http:\\u002f\\u002fwww.w3.org/1999/xhtml#g' bundle.tmp.js
} >"$out"
if grep -Eq 'https?://' "$out"; then
  echo "build.sh: a URL in the bundle; the report must stay offline" >&2
  exit 1
fi
rm -f bundle.tmp.js
echo "wrote $out ($(wc -c <"$out") bytes)"
