#!/usr/bin/env bash
# Installs the Debian 12 packages macrocal needs; skips what is there.
set -euo pipefail
packages=(cmake ninja-build g++ pkg-config
  libeigen3-dev libsuitesparse-dev libmetis-dev
  # OpenBLAS becomes CHOLMOD's libblas.so.3: its factorisation runs ~2x
  # faster than with ATLAS; serial beats the pthreads build on 2 cores.
  libopenblas0-serial liblapack-dev
  libboost-graph-dev libboost-math-dev
  libgtest-dev libgmock-dev libbenchmark-dev libceres-dev
  libcli11-dev nlohmann-json3-dev
  # hypre's BoomerAMG (with Open MPI) for the iterative solver at scale.
  libhypre-dev
  # Ipopt (with MUMPS) for the auto-calibration's quadratic program.
  coinor-libipopt-dev
  # The benchmarks' peers and plots (benchmarks/scale.py).
  python3-numpy python3-scipy python3-pandas python3-matplotlib
  # The Python package (apps/python) and its tests.
  pybind11-dev python3-dev python3-pytest
  # The fuzz harnesses (apps/scripts/fuzz.sh): clang with libFuzzer.
  clang libclang-rt-14-dev
  # The API reference (docs/api.md): the ctest label "doc" runs doxygen.
  doxygen
  # The HTML report (apps/python/macrocal/report.py): its tests run pytest and
  # load the report in headless Chromium.
  python3-pytest chromium)
missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if ((${#missing[@]})); then
  echo "setup: installing ${missing[*]}"
  sudo_cmd=()
  [ "$(id -u)" -ne 0 ] && sudo_cmd=(sudo)
  "${sudo_cmd[@]}" apt-get update -qq
  DEBIAN_FRONTEND=noninteractive "${sudo_cmd[@]}" apt-get install -y -qq --no-install-recommends "${missing[@]}"
else
  echo "setup: all packages present"
fi
