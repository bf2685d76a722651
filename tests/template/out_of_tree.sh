#!/usr/bin/env bash
# usage: out_of_tree.sh BUILD_DIR SOURCE_DIR
set -euo pipefail
build="$1"; src="$2"
work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT
cmake --install "$build" --prefix "$work/prefix" >/dev/null
cmake -S "$src/examples/enhancer-template" -B "$work/gw" -DCMAKE_PREFIX_PATH="$work/prefix" >/dev/null
cmake --build "$work/gw" >/dev/null
ctest --test-dir "$work/gw" --output-on-failure
aie="$work/prefix/bin/aie"
# The installed host finds the installed built-in plugins and the new one.
"$aie" plugins --plugin-path "$work/gw" > "$work/plugins.txt"
grep -q "^gray_world  (enhancer, version 1.0.0, ABI 1)" "$work/plugins.txt"
grep -q "^clahe_sub  (enhancer" "$work/plugins.txt"
# A frame through it, from a mission-free command line.
"$aie" simulate --trajectory loop --condition turbid_A --frames 2 --seed 3 --out "$work/seq" --quiet >/dev/null
"$aie" enhance --plugin gray_world --param strength=0.5 --plugin-path "$work/gw" \
  --input "$work/seq/rgb" --out "$work/out" --quiet > "$work/enhance.jsonl"
test "$(ls "$work/out"/*.png | wc -l)" -eq 2
grep -q '"chain":"gray_world"' "$work/enhance.jsonl"
# A parameter out of range is refused before any frame, naming it.
if "$aie" enhance --plugin gray_world --param strength=2 --plugin-path "$work/gw" \
     --input "$work/seq/rgb" --out "$work/out2" --quiet 2> "$work/err.txt"; then
  echo "out-of-range parameter accepted"; exit 1
fi
grep -q "parameter 'strength' = 2 is outside its range \[0, 1\]" "$work/err.txt"
echo "out-of-tree plugin: built, tested, listed and run through the installed host"
