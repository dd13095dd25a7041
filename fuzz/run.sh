#!/usr/bin/env bash
# Fuzz one reader for SECONDS (default 600), seeded from fuzz/seeds/TARGET and our fixtures:
#   fuzz/run.sh [TARGET] [SECONDS]
# TARGET is read_wif (default), scene_toml, mesh_obj, mesh_gltf or map_exr.
# Works on stable through RUSTC_BOOTSTRAP; needs `cargo install cargo-fuzz`.
set -euo pipefail
cd "$(dirname "$0")"
target=${1:-read_wif}
seconds=${2:-600}
mkdir -p "corpus/$target"
case "$target" in
  read_wif) cp ../tests/fixtures/*.wif "corpus/$target/" ;;
  scene_toml) cp ../scenes/*.toml "corpus/$target/" ;;
esac
if [ -d "seeds/$target" ]; then cp "seeds/$target"/* "corpus/$target/"; fi
# Small caps keep each run fast: a scene may still ask for the documented maxima, which the
# caps refuse at once, as they would a hostile file.
export DRAWLOOM_MAX_TRIANGLES=${DRAWLOOM_MAX_TRIANGLES:-200000}
export DRAWLOOM_MAX_MAP_PIXELS=${DRAWLOOM_MAX_MAP_PIXELS:-1000000}
RUSTC_BOOTSTRAP=1 cargo +stable fuzz run "$target" "corpus/$target" -- \
  -max_total_time="$seconds" -max_len=65536 -timeout=5 -rss_limit_mb=4096 -print_final_stats=1
