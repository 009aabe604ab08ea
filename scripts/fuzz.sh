#!/usr/bin/env bash
# Builds the libFuzzer targets with clang (ASan + UBSan, coverage) in
# build-fuzz/ and runs each for SECONDS (default 60) from the seed corpus in
# tests/fuzz/corpus/<target>. New inputs go to build-fuzz/corpus/<target>,
# crashes to build-fuzz/artifacts/; the repository's corpus is only read.
# Exit 1 when a target crashed, leaked or timed out (docs/reliability.md).
# Usage: scripts/fuzz.sh [SECONDS] [TARGET ...]   (targets: chunk config csv learner)
set -euo pipefail
cd "$(dirname "$0")/.."
seconds=${1:-60}
shift || true
targets=("$@")
if [ "${#targets[@]}" -eq 0 ]; then targets=(chunk config csv learner); fi
command -v clang++ >/dev/null || { echo "fuzz: clang++ is not installed (scripts/setup.sh)" >&2; exit 1; }

dir=${FUZZ_BUILD_DIR:-build-fuzz}
cmake -S . -B "$dir" -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo -DCMAKE_CXX_COMPILER=clang++ \
  -DCROWDRL_FUZZ=ON -DCROWDRL_BUILD_TESTS=ON -DCROWDRL_BUILD_BENCH=OFF >/dev/null
fuzzers=()
for t in "${targets[@]}"; do fuzzers+=("${t}_fuzzer"); done
echo "fuzz: building ${fuzzers[*]} in $dir"
cmake --build "$dir" --target "${fuzzers[@]}"

mkdir -p "$dir/artifacts"
failed=0
for t in "${targets[@]}"; do
  corpus="$dir/corpus/$t"
  mkdir -p "$corpus"
  echo "fuzz: $t for ${seconds} s"
  # -timeout: one input may take at most 10 s; -rss_limit_mb bounds memory.
  if ! "$dir/tests/fuzz/${t}_fuzzer" "$corpus" "tests/fuzz/corpus/$t" \
      -max_total_time="$seconds" -timeout=10 -rss_limit_mb=2048 -print_final_stats=1 \
      -artifact_prefix="$dir/artifacts/${t}-" 2> "$dir/${t}.log"; then
    echo "fuzz: $t FAILED; see $dir/${t}.log and $dir/artifacts/" >&2
    tail -40 "$dir/${t}.log" >&2
    failed=1
  else
    grep -E "stat::number_of_executed_units|stat::new_units_added" "$dir/${t}.log" |
      sed "s/^/fuzz: $t: /"
  fi
done
exit "$failed"
