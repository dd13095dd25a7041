#!/usr/bin/env bash
# Equal-time quality against an earlier commit's binary, in one run: for each scene, the
# earlier binary renders 16 spp and its render time T is read; this binary then renders for
# T (`--time T`), with and without `--denoise`; each image's RMSE against a reference of
# REF_SPP samples (this binary, another seed) is printed with the ratio old ÷ new. The 16-spp
# noise of this binary is printed too (RMSE over the reference's mean).
#
# The old image is also measured against a reference the old binary renders itself ("old,
# own"): where the model or the scene changed between the two commits (the built-in demo
# went to true scale in f738ec7), the first figure counts that change as the old binary's
# error, and only the second is its noise.
#
#   benches/equal-time.sh                 # against HEAD~1
#   BASE=f373b56 benches/equal-time.sh    # against a chosen commit
#   STEP=references benches/equal-time.sh # only the references (untimed; slow)
#   OLD_BIN=/path/to/drawloom BASE=… …    # a binary of BASE already built
#
# Scenes: the demo, the close-up benchmark scene, the gallery's gaps scene lit from behind,
# and a cloth under a lamp and a dim sky (benches/scenes/quality/). Images are W × H (default
# 160 × 120) so that 4096-spp references take minutes. Run on an idle machine: the two
# binaries' times are compared.
set -euo pipefail
cd "$(dirname "$0")/.."
BASE=${BASE:-HEAD~1}
W=${W:-160}
H=${H:-120}
REF_SPP=${REF_SPP:-4096}
STEP=${STEP:-all}
OUT=benches/scenes/generated/equal-time
mkdir -p "$OUT"
cargo build --release -q -p drawloom
NEW=./target/release/drawloom
base_commit=$(git rev-parse --short "$BASE")
BASE_DIR=$OUT/base-$base_commit
if [ -n "${OLD_BIN:-}" ]; then
  OLD=$OLD_BIN # a binary of BASE built already
else
  if [ ! -x "$BASE_DIR/target/release/drawloom" ]; then
    [ -d "$BASE_DIR" ] || git worktree add -f --detach "$BASE_DIR" "$base_commit" >/dev/null
    (cd "$BASE_DIR" && cargo build --release -q -p drawloom)
  fi
  OLD=$BASE_DIR/target/release/drawloom
fi

scenes="demo closeup gaps-backlit lamp-sky"
input() { # scene -> the render's input argument (none for the demo)
  if [ "$1" = demo ]; then echo ""; else echo "benches/scenes/quality/$1.toml"; fi
}
render_s() { sed -n 's/^render \([0-9.]*\) s.*/\1/p'; }
rel() { "$NEW" diff "$1" "$2" --json | sed -n 's/.*"relative_rmse": \([0-9.e+-]*\).*/\1/p'; }

for s in $scenes; do
  ref=$OUT/$s-ref-${W}x$H-$REF_SPP.exr
  if [ ! -f "$ref" ]; then
    # shellcheck disable=SC2046
    "$NEW" render $(input "$s") --width "$W" --height "$H" --spp "$REF_SPP" --seed 99 -o "$ref" 2>/dev/null
  fi
  ref_old=$OUT/$s-ref-$base_commit-${W}x$H-$REF_SPP.exr
  if [ ! -f "$ref_old" ]; then
    # shellcheck disable=SC2046
    "$OLD" render $(input "$s") --width "$W" --height "$H" --spp "$REF_SPP" --seed 99 -o "$ref_old" 2>/dev/null
  fi
done
[ "$STEP" = references ] && exit 0

printf 'base %s, %s × %s, reference %s spp\n' "$base_commit" "$W" "$H" "$REF_SPP"
printf '%-13s %8s  %10s  %10s  %10s  %7s  %7s  %9s  %10s  %7s  %7s\n' scene "T (s)" "old 16spp" "new, T" \
  "new+dn, T" "old÷new" "old÷dn" "new 16spp" "old, own" "own÷new" "own÷dn"
for s in $scenes; do
  ref=$OUT/$s-ref-${W}x$H-$REF_SPP.exr
  ref_old=$OUT/$s-ref-$base_commit-${W}x$H-$REF_SPP.exr
  args=($(input "$s") --width "$W" --height "$H")
  t=$("$OLD" render "${args[@]}" --spp 16 --stats -o "$OUT/$s-old.exr" 2>&1 | render_s)
  "$NEW" render "${args[@]}" --time "$t" -o "$OUT/$s-new.exr" 2>/dev/null
  "$NEW" render "${args[@]}" --time "$t" --denoise -o "$OUT/$s-dn.exr" 2>/dev/null
  "$NEW" render "${args[@]}" --spp 16 -o "$OUT/$s-new16.exr" 2>/dev/null
  e_old=$(rel "$OUT/$s-old.exr" "$ref")
  e_new=$(rel "$OUT/$s-new.exr" "$ref")
  e_dn=$(rel "$OUT/$s-dn.exr" "$ref")
  e_16=$(rel "$OUT/$s-new16.exr" "$ref")
  e_own=$(rel "$OUT/$s-old.exr" "$ref_old")
  awk -v s="$s" -v t="$t" -v o="$e_old" -v n="$e_new" -v d="$e_dn" -v x="$e_16" -v w="$e_own" 'BEGIN {
    printf "%-13s %8.2f  %9.2f%%  %9.2f%%  %9.2f%%  %7.2f  %7.2f  %8.2f%%  %9.2f%%  %7.2f  %7.2f\n",
      s, t, 100 * o, 100 * n, 100 * d, o / n, o / d, 100 * x, 100 * w, w / n, w / d }'
done
