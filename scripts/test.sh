#!/usr/bin/env bash
# The test command (README command 2, and what .ci/run calls): set up, build,
# run every test except the "slow" label. Extra arguments go to ctest, e.g.
#   scripts/test.sh -R Orca      or      scripts/test.sh -L slow
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/setup.sh
cd "${BUILD_DIR:-build}"
if [ "$#" -eq 0 ]; then set -- -LE slow; fi
ctest --output-on-failure -j2 --timeout 600 "$@"
