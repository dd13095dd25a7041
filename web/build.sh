#!/usr/bin/env bash
# Builds web/pkg/: drawloom-web compiled to WebAssembly and its wasm-bindgen glue (no bundler,
# nothing downloaded but crates). Needs the wasm32 target and wasm-bindgen-cli 0.2.100, which it
# installs when they are missing.
set -euo pipefail
cd "$(dirname "$0")/.."
rustup target list --installed 2>/dev/null | grep -q wasm32-unknown-unknown \
  || rustup target add wasm32-unknown-unknown
if ! wasm-bindgen --version 2>/dev/null | grep -q " 0.2.100"; then
  cargo install wasm-bindgen-cli --version 0.2.100 --locked
fi
cargo build --release --target wasm32-unknown-unknown -p drawloom-web
wasm-bindgen --target web --no-typescript --out-dir web/pkg \
  target/wasm32-unknown-unknown/release/drawloom_web.wasm
echo "built web/pkg ($(du -h web/pkg/drawloom_web_bg.wasm | cut -f1) of WebAssembly)"
