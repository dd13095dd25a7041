#!/usr/bin/env bash
# drawloom against Mitsuba 3 on the two benchmark scenes of ../shared/bench, side by side in one
# run: the same camera, lights and mesh (the OBJ that make_scenes.py writes), 720×576, depth 3,
# at 16 and 64 spp; drawloom with its cloth material on a 2/2 twill, Mitsuba with its textured
# diffuse (llvm_ad_rgb and scalar_rgb). The two alternate, so the machine's load is shared
# alike, and the script prints each time and the ratios.
#
# Needs: a Python with numpy and imageio (for make_scenes.py) and, for the Mitsuba half,
# `pip install -r ../shared/bench/requirements.txt` (and libllvm19 for llvm_ad_rgb). Set
# PYTHON to that interpreter. Without Mitsuba the drawloom half still runs.
set -euo pipefail
cd "$(dirname "$0")/.."
PYTHON=${PYTHON:-python3}
OUT=benches/scenes/generated
REPEATS=${REPEATS:-3}
# The Mitsuba harness writes next to itself (bench/scenes, bench/out): run a copy, since
# ../shared is read-only.
BENCH=$OUT/bench
mkdir -p "$BENCH"
cp ../shared/bench/*.py ../shared/bench/requirements.txt "$BENCH/"
if [ ! -f "$OUT/drape.obj" ]; then
  "$PYTHON" "$BENCH/make_scenes.py" --out "$OUT"
fi
mkdir -p "$BENCH/scenes"
cp "$OUT"/*.obj "$OUT"/*.json "$OUT"/*.png "$OUT"/*.ply "$BENCH/scenes/" 2>/dev/null || true
cargo build --release -q -p drawloom
have_mitsuba=0
if "$PYTHON" -c "import mitsuba" 2>/dev/null; then have_mitsuba=1; fi

median() { sort -g | awk '{a[NR]=$1} END {print a[int((NR+1)/2)]}'; }

ours() { # scene spp -> seconds (render only)
  ./target/release/drawloom render "benches/scenes/$1.toml" --spp "$2" --stats -o "$OUT/drawloom-$1-$2.png" 2>&1 \
    | sed -n 's/^render \([0-9.]*\) s.*/\1/p'
}

theirs() { # scene spp variant -> seconds (the "median render s" column of its table)
  (cd "$BENCH" && "$PYTHON" mitsuba_bench.py --variants "$3" --scenes "$1" --bsdfs diffuse \
    --spp "$2" --repeats 1 --threads "$(nproc)" 2>/dev/null) \
    | awk -F'|' -v s="$1" -v v="$3" -v n="$2" \
      '{gsub(/ /, "")} $2 == s && $3 == v && $4 == "diffuse" && $5 == n {print $6}'
}

printf '%-8s %4s  %10s  %12s  %12s  %8s  %8s\n' scene spp drawloom llvm_ad_rgb scalar_rgb "÷llvm" "÷scalar"
for scene in closeup drape; do
  for spp in 16 64; do
    d=(); l=(); s=()
    for _ in $(seq "$REPEATS"); do
      d+=("$(ours "$scene" "$spp")")
      if [ "$have_mitsuba" = 1 ]; then
        l+=("$(theirs "$scene" "$spp" llvm_ad_rgb)")
        s+=("$(theirs "$scene" "$spp" scalar_rgb)")
      fi
    done
    dm=$(printf '%s\n' "${d[@]}" | median)
    if [ "$have_mitsuba" = 1 ]; then
      lm=$(printf '%s\n' "${l[@]}" | median); sm=$(printf '%s\n' "${s[@]}" | median)
      printf '%-8s %4s  %9.2fs  %11.2fs  %11.2fs  %8.2f  %8.2f\n' "$scene" "$spp" "$dm" "$lm" "$sm" \
        "$(echo "$dm / $lm" | bc -l)" "$(echo "$dm / $sm" | bc -l)"
    else
      printf '%-8s %4s  %9.2fs  %12s  %12s\n' "$scene" "$spp" "$dm" "(no mitsuba)" "(no mitsuba)"
    fi
  done
done
