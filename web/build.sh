#!/usr/bin/env bash
# Builds the app for the browser into target/web/: the wasm build of hexacal-web, its
# JavaScript glue (wasm-bindgen, the version the lock names) and web/index.html beside them.
# Any static file server serves the folder:
#   python3 -m http.server -d target/web
set -euo pipefail
cd "$(dirname "$0")/.."

version=$(grep -A1 '^name = "wasm-bindgen"$' Cargo.lock | sed -n 's/^version = "\(.*\)"/\1/p')
if ! command -v wasm-bindgen >/dev/null 2>&1 || [ "$(wasm-bindgen --version | cut -d' ' -f2)" != "$version" ]; then
    echo "web/build.sh: wasm-bindgen $version is needed: cargo install wasm-bindgen-cli --version $version" >&2
    exit 1
fi
rustup target list --installed 2>/dev/null | grep -q wasm32-unknown-unknown \
    || rustup target add wasm32-unknown-unknown

cargo build --release --locked --bin hexacal-web --features web --target wasm32-unknown-unknown
built="${CARGO_TARGET_DIR:-target}/wasm32-unknown-unknown/release/hexacal-web.wasm"
out=target/web
rm -rf "$out"
mkdir -p "$out"
wasm-bindgen --target web --no-typescript --out-dir "$out" "$built"
# wasm-opt is not run: on this build the page it optimises stops at load with Debian 12's
# binaryen 108 (wasm-bindgen's table of JavaScript values made a table of functions) and draws
# no frame with binaryen 132, for 5.4 → 5.1 MB gzip.
cp web/index.html "$out/"
echo "$out: $(du -sh "$out" | cut -f1); serve it with: python3 -m http.server -d $out"
