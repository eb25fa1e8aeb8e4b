#!/usr/bin/env bash
# Builds the libFuzzer harnesses of tests/fuzz (clang, ASan + UBSan, in
# build/fuzz) and runs each for SECONDS (default 60) on one core, from its
# seed corpus and dictionary. Prints executions and coverage per harness;
# copies every crash, leak, timeout or out-of-memory input to
# tests/fuzz/crashes/<harness>/ and then fails. The corpus each run grows
# stays in build/fuzz/corpus/<harness> (the seeds in the source tree are
# not changed). Usage: fuzz.sh [SECONDS] [HARNESS...]
set -euo pipefail
root=$(cd "$(dirname "$0")/../.." && pwd)
seconds=${1:-60}
shift || true
"$root/apps/scripts/setup.sh"
build="$root/build/fuzz"
harnesses=("$@")
if ((${#harnesses[@]} == 0)); then
  for f in "$root"/tests/fuzz/*_fuzzer.cc; do
    n=$(basename "$f" _fuzzer.cc)
    harnesses+=("$n")
  done
fi
launcher=()
if command -v ccache > /dev/null; then
  launcher=(-DCMAKE_CXX_COMPILER_LAUNCHER=ccache)
  # Paths relative to the checkout: another clone hits the same cache.
  export CCACHE_BASEDIR=${CCACHE_BASEDIR:-$root}
fi
mkdir -p "$build"
cmake -S "$root" -B "$build" -G Ninja -DCMAKE_BUILD_TYPE=Debug \
  -DCMAKE_CXX_COMPILER=clang++ -DMACROCAL_FUZZ=ON -DMACROCAL_BUILD_TESTS=OFF \
  -DMACROCAL_BUILD_BENCHMARKS=OFF "${launcher[@]}" > "$build.configure.log" 2>&1 \
  || { cat "$build.configure.log"; exit 1; }
targets=()
for h in "${harnesses[@]}"; do targets+=("fuzz_$h"); done
cmake --build "$build" -j "${FUZZ_BUILD_JOBS:-$(nproc)}" --target "${targets[@]}"

export ASAN_OPTIONS=${ASAN_OPTIONS:-abort_on_error=1:detect_leaks=1}
export UBSAN_OPTIONS=${UBSAN_OPTIONS:-print_stacktrace=1:halt_on_error=1}
found=0
printf '%-20s %8s %12s %8s %8s %8s  %s\n' harness seconds executions exec/s cov ft crashes
for h in "${harnesses[@]}"; do
  seeds="$root/tests/fuzz/corpus/$h"
  work="$build/corpus/$h"
  artifacts="$build/artifacts/$h"
  log="$build/logs/$h.log"
  mkdir -p "$work" "$artifacts" "$(dirname "$log")"
  rm -f "$artifacts"/*
  "$build/tests/fuzz/fuzz_$h" -max_total_time="$seconds" -max_len=4096 \
    -timeout=10 -rss_limit_mb=2048 -print_final_stats=1 \
    -dict="$root/tests/fuzz/dictionaries/$h.dict" \
    -artifact_prefix="$artifacts/" "$work" "$seeds" > "$log" 2>&1 || true
  execs=$(sed -n 's/^stat::number_of_executed_units: *//p' "$log" | tail -1)
  rate=$(sed -n 's/^stat::average_exec_per_sec: *//p' "$log" | tail -1)
  last=$(grep -E '^#[0-9]+' "$log" | tail -1 || true)
  cov=$(sed -n 's/.* cov: \([0-9]*\).*/\1/p' <<< "$last")
  ft=$(sed -n 's/.* ft: \([0-9]*\).*/\1/p' <<< "$last")
  crashes=0
  for a in "$artifacts"/*; do
    [ -e "$a" ] || continue
    mkdir -p "$root/tests/fuzz/crashes/$h"
    cp "$a" "$root/tests/fuzz/crashes/$h/"
    crashes=$((crashes + 1))
    echo "fuzz: $h: $(basename "$a") saved to tests/fuzz/crashes/$h/ (log: $log)" >&2
  done
  printf '%-20s %8s %12s %8s %8s %8s  %s\n' "$h" "$seconds" "${execs:-?}" \
    "${rate:-?}" "${cov:-?}" "${ft:-?}" "$crashes"
  ((crashes == 0)) || { found=1; grep -m3 -E 'ERROR|property failed|runtime error' "$log" >&2 || true; }
done
exit "$found"
