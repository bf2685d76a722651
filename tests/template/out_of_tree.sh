#!/usr/bin/env bash
# usage: out_of_tree.sh BUILD_DIR SOURCE_DIR [SANITIZERS]
set -euo pipefail
build="$1"; src="$2"; sanitize="${3:-}"
# An install from a sanitizer build (AIE_SANITIZE) has an instrumented
# libaie_proto, which an uninstrumented test program cannot load (ASan's
# runtime must come first), so the examples are built with the same
# -fsanitize= list; their plugins then run instrumented in the host too.
flags=()
if [ -n "$sanitize" ]; then
  flags=("-DCMAKE_CXX_FLAGS=-fsanitize=$sanitize -fno-omit-frame-pointer"
         "-DCMAKE_EXE_LINKER_FLAGS=-fsanitize=$sanitize"
         "-DCMAKE_SHARED_LINKER_FLAGS=-fsanitize=$sanitize")
fi
work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT
cmake --install "$build" --prefix "$work/prefix" >/dev/null
# Every example builds against the install alone and passes its own unit
# tests (the SDK's harness, aie/sdk/testing.hpp); GoogleTest is required here.
for ex in enhancer-template running-white-balance brightness-classifier; do
  cmake -S "$src/examples/$ex" -B "$work/$ex" -DCMAKE_PREFIX_PATH="$work/prefix" "${flags[@]}" >/dev/null
  cmake --build "$work/$ex" >/dev/null
  ctest --test-dir "$work/$ex" --output-on-failure --no-tests=error
done
mkdir "$work/gw"
cp "$work"/*/gray_world.so "$work"/*/running_white_balance.so "$work"/*/brightness_classifier.so "$work/gw/"
aie="$work/prefix/bin/aie"
# The installed host finds the installed built-in plugins and the new ones.
"$aie" plugins --plugin-path "$work/gw" > "$work/plugins.txt"
grep -q "^gray_world  (enhancer, version 1.0.0, ABI 1)" "$work/plugins.txt"
grep -q "^running_white_balance  (enhancer, version 1.0.0, ABI 1)" "$work/plugins.txt"
grep -q "^brightness_classifier  (classifier, version 1.0.0, ABI 1)" "$work/plugins.txt"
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
# The temporal one over a sequence, with the frames' context.
"$aie" enhance --plugin running_white_balance --plugin-path "$work/gw" \
  --input "$work/seq/rgb" --out "$work/out3" --quiet > "$work/enhance3.jsonl"
test "$(ls "$work/out3"/*.png | wc -l)" -eq 2
echo "out-of-tree plugins: built, tested, listed and run through the installed host"
