#!/usr/bin/env bash
# Instructions a sample of a drawloom binary on a bench scene, from callgrind: the inclusive
# count of `PathTracer::add_samples_to` over spp × width × height. One thread (`--threads 1`),
# so that rayon does not run part of the work outside the function. Deterministic, so it
# tells apart changes smaller than the machine's timing noise; a callgrind run is ~50× slower
# than the render.
#
#   benches/instructions.sh BIN SCENE [SPP W H]    # default 8 spp at 360 × 288
set -euo pipefail
cd "$(dirname "$0")/.."
bin=$1 scene=$2 spp=${3:-8} w=${4:-360} h=${5:-288}
out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT
valgrind --tool=callgrind --callgrind-out-file="$out/cg.out" "$bin" render "benches/scenes/$scene.toml" \
  --spp "$spp" --width "$w" --height "$h" --threads 1 -o "$out/image.exr" >/dev/null 2>&1
callgrind_annotate --inclusive=yes "$out/cg.out" 2>/dev/null \
  | grep -F 'PathTracer::add_samples_to [' \
  | awk -v n=$((spp * w * h)) '{gsub(",", "", $1); printf "%.1f instructions a sample\n", $1 / n}'
