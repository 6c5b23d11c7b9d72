#!/usr/bin/env bash
# Builds the web page into web/dist: the wasm32 target (added when missing), wasm-bindgen-cli
# at exactly the version of wasm-bindgen in Cargo.lock (installed from crates.io when the
# one on PATH is missing or another version), the web crate in the `wasm` profile, then
# wasm-bindgen's JavaScript glue beside web/static's page. Serve it with
#   python3 -m http.server -d web/dist --bind 127.0.0.1 8000
set -euo pipefail
cd "$(dirname "$0")/.."

version=$(grep -A1 '^name = "wasm-bindgen"$' Cargo.lock | sed -n 's/^version = "\(.*\)"$/\1/p')
[ -n "$version" ] || { echo "build-web: no wasm-bindgen in Cargo.lock" >&2; exit 1; }

rustup target list --installed | grep -qx wasm32-unknown-unknown ||
  rustup target add wasm32-unknown-unknown

export PATH="$HOME/.cargo/bin:$PATH"
if [ "$(wasm-bindgen --version 2>/dev/null)" != "wasm-bindgen $version" ]; then
  echo "build-web: installing wasm-bindgen-cli $version"
  # Its own lock first; where the registry lacks a locked version, the newest compatible.
  cargo install -q wasm-bindgen-cli --version "$version" --locked ||
    cargo install -q wasm-bindgen-cli --version "$version"
fi

cargo build -q --locked -p hermite-web --target wasm32-unknown-unknown --profile wasm
rm -rf web/dist
mkdir -p web/dist
wasm-bindgen --target web --no-typescript --out-dir web/dist \
  target/wasm32-unknown-unknown/wasm/hermite_web.wasm
cp web/static/index.html web/static/page.js web/dist/
echo "build-web: web/dist ($(du -sh web/dist | cut -f1)); serve it with"
echo "  python3 -m http.server -d web/dist --bind 127.0.0.1 8000"
