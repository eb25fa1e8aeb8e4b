#!/usr/bin/env bash
# Configures and builds macrocal. Usage: build.sh BUILD_DIR [cmake options...]
# With TARGET=name in the environment only that target is built.
set -euo pipefail
root=$(cd "$(dirname "$0")/../.." && pwd)
build=${1:?build directory}; shift
mkdir -p "$(dirname "$build")"
cmake -S "$root" -B "$build" -G Ninja -DCMAKE_BUILD_TYPE=Release "$@" > "$build.configure.log" 2>&1 \
  || { cat "$build.configure.log"; exit 1; }
cmake --build "$build" -j "$(nproc)" ${TARGET:+--target "$TARGET"}
