#!/usr/bin/env bash
# Installs macrocal from BUILD_DIR into a fresh prefix, then configures,
# builds and runs examples/library as a separate CMake project against that
# installed tree (find_package(macrocal)): the headers, the exported targets
# and the libraries are all a user of an installation gets.
#
#   install_consumer_test.sh SOURCE_DIR BUILD_DIR WORK_DIR
set -euo pipefail
source_dir=$1 build_dir=$2 work=$3
rm -rf "$work" && mkdir -p "$work"
prefix=$work/prefix
cmake --install "$build_dir" --prefix "$prefix" > "$work/install.log"

# What an installation holds.
for f in include/macrocal/calibration.h include/macrocal/ranging/tof_model.h \
         include/macrocal/clock/clock_model.h include/macrocal/temperature/temperature_model.h \
         include/macrocal/builtin/builtin_plugins.h lib/cmake/macrocal/macrocalConfig.cmake \
         lib/cmake/macrocal/macrocalConfigVersion.cmake lib/cmake/macrocal/macrocalTargets.cmake \
         bin/macrocal; do
  [ -e "$prefix/$f" ] || { echo "not installed: $f"; exit 1; }
done
# No private dependency leaks into the exported interface.
if grep -E 'CHOLMOD|HYPRE|IPOPT|ceres|CLI11|Eigen' "$prefix/lib/cmake/macrocal/macrocalTargets.cmake"; then
  echo "the exported targets name a private dependency"; exit 1
fi
# The installed program runs from its own libraries.
"$prefix/bin/macrocal" --version
ldd "$prefix/bin/macrocal" | grep libmacrocal_core | grep -q "=> $prefix/" \
  || { echo "bin/macrocal does not load the installed libmacrocal_core"; ldd "$prefix/bin/macrocal"; exit 1; }

# The installed Python package (when built) imports from the prefix and
# loads the installed libraries; the installed program's report finds it.
site=$(ls -d "$prefix"/lib/python3*/dist-packages 2>/dev/null | head -1 || true)
if [ -n "$site" ] && [ -e "$site/macrocal/__init__.py" ]; then
  (cd "$work" && PYTHONPATH="$site" /usr/bin/python3 -c '
import macrocal, sys
assert macrocal.__file__.startswith(sys.argv[1]), macrocal.__file__
sim = macrocal.simulate("calamari", seed=5)
fit = macrocal.fit(sim.observations, model="tof", unit="cm")
print("installed package:", macrocal.__version__, len(fit.parameters), "parameters")
' "$site")
  "$prefix/bin/macrocal" simulate calamari --seed 5 -o "$work/obs.csv"
  "$prefix/bin/macrocal" fit --model tof --unit cm "$work/obs.csv" -o "$work/params.json"
  env -u PYTHONPATH "$prefix/bin/macrocal" report --params "$work/params.json" "$work/obs.csv" \
    -o "$work/report.html" --no-compare
  grep -q "<html" "$work/report.html" || { echo "the installed report wrote no HTML"; exit 1; }
fi

# A separate project (unoptimised: quick to build).
cmake -S "$source_dir/examples/library" -B "$work/consumer" -G Ninja \
  -DCMAKE_BUILD_TYPE=Debug -DCMAKE_PREFIX_PATH="$prefix" > "$work/configure.log" 2>&1 \
  || { cat "$work/configure.log"; exit 1; }
cmake --build "$work/consumer"
for example in calibrate_tof_testbed synchronise_clocks calibrate_temperature_array; do
  ldd "$work/consumer/$example" | grep libmacrocal_core | grep -q "=> $prefix/" \
    || { echo "$example does not load the installed libraries"; exit 1; }
  "$work/consumer/$example" > "$work/$example.out" \
    || { cat "$work/$example.out"; echo "$example failed"; exit 1; }
  tail -1 "$work/$example.out"
done
echo "consumer project built and ran against $prefix"

# The libraries alone configure without CLI11 (find_package(CLI11) is
# disabled: it would fail if called); as a subproject, only the libraries
# are built by default.
cmake -S "$source_dir" -B "$work/libraries-only" -G Ninja -DMACROCAL_BUILD_CLI=OFF \
  -DMACROCAL_BUILD_TESTS=OFF -DMACROCAL_BUILD_BENCHMARKS=OFF -DMACROCAL_BUILD_EXAMPLES=OFF \
  -DMACROCAL_BUILD_PYTHON=OFF -DCMAKE_DISABLE_FIND_PACKAGE_CLI11=ON > "$work/libraries-only.log" 2>&1 \
  || { cat "$work/libraries-only.log"; echo "the libraries need CLI11"; exit 1; }
mkdir -p "$work/parent"
cat > "$work/parent/CMakeLists.txt" <<PARENT
cmake_minimum_required(VERSION 3.22)
project(parent LANGUAGES CXX)
add_subdirectory("$source_dir" macrocal)
foreach(option CLI TESTS BENCHMARKS EXAMPLES)
  if(MACROCAL_BUILD_\${option})
    message(FATAL_ERROR "MACROCAL_BUILD_\${option} is on in a subproject")
  endif()
endforeach()
if(NOT TARGET macrocal::macrocal OR NOT TARGET macrocal::ranging)
  message(FATAL_ERROR "the subproject has no macrocal::macrocal or macrocal::ranging")
endif()
PARENT
cmake -S "$work/parent" -B "$work/parent/build" -G Ninja -DCMAKE_DISABLE_FIND_PACKAGE_CLI11=ON \
  > "$work/parent.log" 2>&1 || { cat "$work/parent.log"; echo "macrocal as a subproject failed"; exit 1; }
echo "the libraries configure without CLI11, alone and as a subproject"
