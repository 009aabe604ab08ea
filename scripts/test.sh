#!/usr/bin/env bash
# The test command (README command 2, and what .ci/run calls): set up, build,
# run every test except the "slow" label; in CI (CI=true) also the sanitizer
# subset that fits its time. Extra arguments go to ctest instead, e.g.
#   scripts/test.sh -R Orca      or      scripts/test.sh -L slow
set -euo pipefail
cd "$(dirname "$0")/.."
root=$PWD
scripts/setup.sh
cd "${BUILD_DIR:-build}"
ci_sanitizers=false
if [ "$#" -eq 0 ]; then
  set -- -LE slow
  if [ "${CI:-}" = "true" ]; then ci_sanitizers=true; fi
fi
ctest --output-on-failure -j2 --timeout 600 "$@"
if [ "$ci_sanitizers" = true ]; then
  # What of the sanitizer runs fits CI's time (docs/reliability.md): ASan +
  # UBSan on the unit tests that need no LibTorch, TSan on the hub. The
  # learner fuzz target links LibTorch: scripts/fuzz.sh runs it under ASan +
  # UBSan (the slow suite).
  cd "$root"
  SANITIZE_TARGETS="env_test proto_test common_test config_test hub_test server_test chunk_fuzz_replay \
config_fuzz_replay csv_fuzz_replay" scripts/sanitize.sh asan -L unit -E '^FuzzCorpus[.]learner$'
  scripts/sanitize.sh tsan
fi
