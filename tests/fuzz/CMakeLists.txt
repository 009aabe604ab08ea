# Fuzz targets (libFuzzer entry points) for the parsers of untrusted input:
# trajectory chunks (up to the hub, and on through the learner loop's batch,
# PPO update and bookkeeping with a real network), run configs and the ORCA
# CSV. In the default
# build each is linked to replay_main.cc and runs its seed corpus as a unit
# test; with -DCROWDRL_FUZZ=ON under clang (scripts/fuzz.sh) each also becomes
# a real libFuzzer binary, <name>_fuzzer.
set(CROWDRL_FUZZ_CORPUS ${CMAKE_CURRENT_SOURCE_DIR}/corpus)
set(fuzz_libs_chunk crowdrl_learner_service crowdrl_common crowdrl_proto)
set(fuzz_libs_config crowdrl_config)
set(fuzz_libs_csv crowdrl_common)
set(fuzz_libs_learner crowdrl_learner)

foreach(name chunk config csv learner)
  add_executable(${name}_fuzz_replay ${name}_fuzzer.cc replay_main.cc)
  target_link_libraries(${name}_fuzz_replay PRIVATE ${fuzz_libs_${name}} crowdrl_warnings)
  target_include_directories(${name}_fuzz_replay PRIVATE ${PROJECT_SOURCE_DIR})
  add_test(NAME FuzzCorpus.${name}
           COMMAND ${name}_fuzz_replay ${CROWDRL_FUZZ_CORPUS}/${name})
  set_tests_properties(FuzzCorpus.${name} PROPERTIES LABELS unit TIMEOUT 120)
  if(CROWDRL_FUZZ)
    add_executable(${name}_fuzzer ${name}_fuzzer.cc)
    target_link_libraries(${name}_fuzzer PRIVATE ${fuzz_libs_${name}})
    target_include_directories(${name}_fuzzer PRIVATE ${PROJECT_SOURCE_DIR})
    target_link_options(${name}_fuzzer PRIVATE -fsanitize=fuzzer)
  endif()
endforeach()

add_executable(make_chunk_seeds make_chunk_seeds.cc)
target_link_libraries(make_chunk_seeds PRIVATE crowdrl_common crowdrl_proto crowdrl_warnings)
target_include_directories(make_chunk_seeds PRIVATE ${PROJECT_SOURCE_DIR})

# The bounded fuzz run (60 s per target, clang build in build-fuzz/): slow suite.
find_program(CROWDRL_CLANGXX clang++)
if(CROWDRL_CLANGXX)
  add_test(NAME FuzzRun COMMAND ${PROJECT_SOURCE_DIR}/scripts/fuzz.sh 60
           WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
  set_tests_properties(FuzzRun PROPERTIES LABELS slow TIMEOUT 3600)
endif()
