#!/usr/bin/env bash
# Time two drawloom binaries against each other, alternating (A, B, A, B, …) so that the
# machine's load and speed state fall on both alike, and print each one's fastest and median
# render time and the ratios B ÷ A. Render time is what `--stats` prints (the scene's loading
# and the image's writing left out).
#
#   benches/ab.sh SCENE SPP RUNS BIN_A BIN_B     # e.g. benches/ab.sh closeup 64 3 old/drawloom target/release/drawloom
#
# SCENE is a file of benches/scenes (closeup, drape; their meshes come from vs-mitsuba.sh).
set -euo pipefail
cd "$(dirname "$0")/.."
scene=$1 spp=$2 runs=$3 a=$4 b=$5
out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT
for _ in $(seq "$runs"); do
  for which in A B; do
    if [ "$which" = A ]; then bin=$a; else bin=$b; fi
    t=$("$bin" render "benches/scenes/$scene.toml" --spp "$spp" --stats -o "$out/$which.png" 2>&1 \
      | sed -n 's/^render \([0-9.]*\) s.*/\1/p')
    echo "$which $t"
  done
done | python3 -c '
import statistics, sys
runs = {}
for line in sys.stdin:
    k, v = line.split()
    runs.setdefault(k, []).append(float(v))
for k in sorted(runs):
    v = sorted(runs[k])
    print(f"{k}: fastest {v[0]:.3f} s, median {statistics.median(v):.3f} s  {v}")
a, b = runs["A"], runs["B"]
print(f"B / A: {min(b) / min(a):.3f} by the fastest, {statistics.median(b) / statistics.median(a):.3f} by the median")
'
