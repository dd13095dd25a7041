#!/usr/bin/env bash
# Fuzz the WIF reader for SECONDS (default 600), seeded from our fixtures.
# Works on stable through RUSTC_BOOTSTRAP; needs `cargo install cargo-fuzz`.
set -euo pipefail
cd "$(dirname "$0")"
seconds=${1:-600}
mkdir -p corpus/read_wif
cp ../tests/fixtures/*.wif corpus/read_wif/
RUSTC_BOOTSTRAP=1 cargo +stable fuzz run read_wif corpus/read_wif -- \
  -max_total_time="$seconds" -max_len=65536 -timeout=2 -rss_limit_mb=2048 -print_final_stats=1
