#!/usr/bin/env bash
# Rebuild three-uvms.min.js, the part of three.js that `uvms animate` inlines into its HTML.
#
# three.js (MIT licence, LICENSE-three.txt beside this file) is taken from the npm registry and
# bundled with esbuild into one minified script that defines the global THREE (only the classes
# uvms/viz/static/animate.js uses, plus OrbitControls from three's examples). The versions are
# pinned; the output is committed, so installing uvms needs neither node nor network.
#
#   bash src/uvms/viz/static/build.sh      # needs node and npm
set -euo pipefail
THREE_VERSION=0.187.0
ESBUILD_VERSION=0.28.2
here="$(cd "$(dirname "$0")" && pwd)"
tmp="$(mktemp -d)"
trap 'rm -rf "$tmp"' EXIT
cd "$tmp"
npm init -y >/dev/null
npm install --no-audit --no-fund --silent "three@$THREE_VERSION" "esbuild@$ESBUILD_VERSION"
cat > entry.js <<'JS'
export { Scene, PerspectiveCamera, WebGLRenderer, Color, AmbientLight, DirectionalLight, HemisphereLight, Mesh,
  MeshStandardMaterial, MeshBasicMaterial, BoxGeometry, CylinderGeometry, SphereGeometry, PlaneGeometry, ConeGeometry,
  BufferGeometry, BufferAttribute, Float32BufferAttribute, Line, LineBasicMaterial, LineSegments, Group,
  Vector3, Quaternion, Matrix4, GridHelper, DoubleSide, EdgesGeometry, REVISION } from 'three';
export { OrbitControls } from 'three/examples/jsm/controls/OrbitControls.js';
JS
./node_modules/.bin/esbuild entry.js --bundle --minify --format=iife --global-name=THREE --legal-comments=none \
  --target=es2020 --log-level=warning --outfile=three-uvms.min.js
{ printf '/* three.js r%s (https://threejs.org), MIT licence: LICENSE-three.txt. Bundled by build.sh with esbuild %s. */\n' \
    "$(echo "$THREE_VERSION" | cut -d. -f2)" "$ESBUILD_VERSION"; cat three-uvms.min.js; } > "$here/three-uvms.min.js"
cp node_modules/three/LICENSE "$here/LICENSE-three.txt"
echo "wrote $here/three-uvms.min.js ($(wc -c < "$here/three-uvms.min.js") bytes)"
