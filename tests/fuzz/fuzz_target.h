// The libFuzzer entry point every target in tests/fuzz defines. Built two
// ways: with clang -fsanitize=fuzzer (scripts/fuzz.sh, the "slow" suite)
// and, in the default build, linked to replay_main.cc, which runs the seed
// corpus through it as a regression test.
#ifndef CROWDRL_TESTS_FUZZ_FUZZ_TARGET_H_
#define CROWDRL_TESTS_FUZZ_FUZZ_TARGET_H_

#include <cstddef>
#include <cstdint>

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size);

#endif  // CROWDRL_TESTS_FUZZ_FUZZ_TARGET_H_
