#!/usr/bin/env bash
# Sets up, builds, and runs the main job on the bundled example: the paper's
# comparison of calibration methods on the simulated 32-node Calamari testbed.
set -euo pipefail
root=$(cd "$(dirname "$0")/../.." && pwd)
"$root/apps/scripts/setup.sh"
mkdir -p "$root/build"
TARGET=macrocal "$root/apps/scripts/build.sh" "$root/build/release"
echo
exec "$root/build/release/apps/macrocal" compare --model tof --unit cm \
  "$root/examples/calamari/calamari-seed5.csv"
