#!/usr/bin/env bash
# Regenerates the pictures of docs/weavers.md. Needs the corpus at ../shared/corpus/wif for
# the archive drafts and the long draft; the rest come from the project's own fixtures.
set -euo pipefail
cd "$(dirname "$0")/.."
cargo build --release -q -p drawloom
D=target/release/drawloom
C=../shared/corpus/wif
O=docs/weavers
mkdir -p "$O"
# The three most colourful drafts of the archive that gives every draft Spacing=0.0185 cm
# (distinct thread colours, then their summed chroma).
for f in vidarn__ThunderLoom/example_scenes/monkeytowel/55116.wif Neon22__pyweaving/123.wif \
    garden-nomes__machine-weaving/test.wif; do
  name=$(basename "$f" .wif)
  [ "$name" = test ] && name=machine-weaving-test
  $D draft "$C/$f" --cell 6 -o "$O/$name-draft.png"
  # As they came: the placeholder spacing taken literally (54 threads a cm).
  $D render "$C/$f" --ends-per-cm 54.05 --picks-per-cm 54.05 --width 480 --height 384 \
    -o "$O/$name-as-they-came.png"
  $D render "$C/$f" --width 480 --height 384 -o "$O/$name-fixed.png"
done
# A long draft, as PNG and as SVG.
$D draft "$C/gx1400__pyweaving_warptracker/pyweaving/Overshot_Honeysuckle.wif" -o "$O/honeysuckle-draft.png"
$D draft "$C/gx1400__pyweaving_warptracker/pyweaving/Overshot_Honeysuckle.wif" -o "$O/honeysuckle-draft.svg"
# Layouts, a sinking shed, a thick-and-thin sett.
$D draft --threading bottom --tie-up left --end-1 right -o "$O/snowflake-scandinavian.png"
$D draft tests/fixtures/sinking.wif --cell 16 -o "$O/sinking-draft.png"
$D draft tests/fixtures/thick_thin.wif -o "$O/thick-thin-draft.png"
$D fabric tests/fixtures/thick_thin.wif --size 8x6cm --width 640 --height 480 -o "$O/thick-thin-fabric.png"
$D fabric tests/fixtures/thick_thin.wif --size 8x6cm --width 640 --height 480 --back -o "$O/thick-thin-fabric-back.png"
$D fabric --size 4x3cm --width 640 --height 480 -o "$O/snowflake-fabric.png"
