#!/usr/bin/env bash
# Sets up, builds and runs every test. With --sanitize: the same under
# AddressSanitizer and UndefinedBehaviorSanitizer (a separate build).
# Tests labelled "slow" (Monte Carlo, scale) run only with --slow.
set -euo pipefail
root=$(cd "$(dirname "$0")/../.." && pwd)
sanitize=0; slow=0
for a in "$@"; do
  case "$a" in
    --sanitize) sanitize=1 ;;
    --slow) slow=1 ;;
    *) echo "usage: test.sh [--sanitize] [--slow]" >&2; exit 2 ;;
  esac
done
"$root/apps/scripts/setup.sh"
mkdir -p "$root/build"
if ((sanitize)); then
  build="$root/build/sanitize"
  "$root/apps/scripts/build.sh" "$build" -DMACROCAL_SANITIZE=ON -DMACROCAL_BUILD_TESTS=ON -DMACROCAL_BUILD_BENCHMARKS=OFF -DCMAKE_BUILD_TYPE=Debug
  export ASAN_OPTIONS=detect_leaks=1:abort_on_error=1 UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1
else
  build="$root/build/release"
  "$root/apps/scripts/build.sh" "$build" -DMACROCAL_BUILD_TESTS=ON -DMACROCAL_BUILD_BENCHMARKS=ON
fi
exclude=(-LE slow)
((slow)) && exclude=()
cd "$build"
ctest --output-on-failure --no-tests=error -j "$(nproc)" "${exclude[@]}"
