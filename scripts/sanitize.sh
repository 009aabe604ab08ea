#!/usr/bin/env bash
# Sanitizer builds (docs/reliability.md, "Sanitizers"):
#   scripts/sanitize.sh asan   ASan + UBSan (gcc) in build-asan/: every unit and
#                              integration test (the crowdrl binary the
#                              integration tests start is instrumented too)
#   scripts/sanitize.sh tsan   TSan (gcc) in build-tsan/: the hub's
#                              concurrency tests (docs/reliability.md says
#                              why not the gRPC ones)
# Extra arguments go to ctest (e.g. -R Hub); SANITIZE_TARGETS="a b" builds
# only those CMake targets. A finding fails the test: UBSan
# does not recover, ASan and TSan stop at the first report.
set -euo pipefail
cd "$(dirname "$0")/.."
mode=${1:-}
shift || true
case "$mode" in
  asan) sanitize=address,undefined; dir=${SANITIZE_BUILD_DIR:-build-asan}
        default_targets=""
        default_tests=(-LE slow) ;;
  tsan) sanitize=thread; dir=${SANITIZE_BUILD_DIR:-build-tsan}
        # The hub (queue, leases, watchers) under concurrent use. Tests that
        # go through gRPC and protobuf are not run: Debian's libraries are not
        # built with TSan (docs/reliability.md, "Sanitizers").
        default_targets="hub_test"
        default_tests=(-R "HubTest|ChunkValidationTest") ;;
  *) echo "usage: $0 asan|tsan [ctest arguments]" >&2; exit 2 ;;
esac
scripts/setup.sh >/dev/null  # packages and the serial OpenBLAS
cmake -S . -B "$dir" -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo -DCROWDRL_SANITIZE="$sanitize" \
  -DCROWDRL_BUILD_TESTS=ON -DCROWDRL_BUILD_BENCH=OFF >/dev/null
# SANITIZE_TARGETS (space-separated) builds only those targets.
targets=${SANITIZE_TARGETS-$default_targets}
echo "sanitize: building ${targets:-everything} with -fsanitize=$sanitize in $dir"
if [ -n "$targets" ]; then
  # shellcheck disable=SC2086
  cmake --build "$dir" --target $targets
else
  cmake --build "$dir"
fi
# Leak checking stays on; the suppressions name leaks inside the Debian
# libraries (LibTorch, gRPC) that are not crowdrl's.
supp="$PWD/scripts/sanitizer_suppressions"
export ASAN_OPTIONS="detect_leaks=1:abort_on_error=0:strict_string_checks=1:detect_stack_use_after_return=0"
export LSAN_OPTIONS="suppressions=$supp/lsan.txt:print_suppressions=0"
export UBSAN_OPTIONS="print_stacktrace=1:halt_on_error=1:suppressions=$supp/ubsan.txt"
export TSAN_OPTIONS="halt_on_error=1:second_deadlock_stack=1:suppressions=$supp/tsan.txt"
cd "$dir"
if [ "$#" -eq 0 ]; then set -- "${default_tests[@]}"; fi
# Instrumented code runs several times slower: a longer per-test timeout.
ctest --output-on-failure -j2 --timeout 1500 "$@"
