#!/usr/bin/env bash
# Regenerates the pictures and figures of docs/bake.md: the built-in draft's maps, and the
# side-by-side check (three.js in headless Chromium against drawloom's render). Needs Node.js,
# `npm ci` in tests/gltf and Debian's Chromium.
set -euo pipefail
cd "$(dirname "$0")/.."
cargo build --release -q -p drawloom
D=target/release/drawloom
O=docs/bake
mkdir -p "$O"
tmp=$(mktemp -d)
$D bake -o "$tmp/maps" --size 256
for face in front back; do
  for map in basecolor normal roughness anisotropy sheen alpha; do
    cp "$tmp/maps/drawloom-$face-$map.png" "$O/$face-$map.png"
  done
done
python3 tests/gltf/side_by_side.py "$tmp/sbs" | tee "$O/side-by-side.txt"
for f in "$tmp"/sbs/*-drawloom.png "$tmp"/sbs/*-three.png; do cp "$f" "$O/"; done
cp "$tmp/sbs/results.json" "$O/side-by-side.json"
rm -rf "$tmp"
