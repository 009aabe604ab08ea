# Test suites (tests/ mirrors the source folders). Labels: every test is
# "unit" or "integration"; the slow suite (learning checks, soak) gets "slow"
# and is not in the default run (README: Tests).
set(CROWDRL_SHARED_DIR "${PROJECT_SOURCE_DIR}/../shared" CACHE PATH
    "The shared/ folder with testdata/ (beside the repository)")
if(NOT EXISTS "${CROWDRL_SHARED_DIR}/testdata/numpy_mt19937_vectors.json")
  message(FATAL_ERROR "shared testdata not found under ${CROWDRL_SHARED_DIR}; "
                      "set -DCROWDRL_SHARED_DIR=/path/to/shared")
endif()

add_library(crowdrl_test_util STATIC test_util.cc)
target_include_directories(crowdrl_test_util PUBLIC ${PROJECT_SOURCE_DIR})
target_compile_definitions(crowdrl_test_util PRIVATE
  CROWDRL_SHARED_DIR="${CROWDRL_SHARED_DIR}"
  CROWDRL_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  CROWDRL_BINARY="$<TARGET_FILE:crowdrl>")
target_link_libraries(crowdrl_test_util PUBLIC
  GTest::gtest protobuf::libprotobuf absl::status crowdrl_warnings)

include(GoogleTest)
# crowdrl_test(NAME LABEL SOURCES... LIBS ...)
function(crowdrl_test name label)
  cmake_parse_arguments(T "" "" "SOURCES;LIBS" ${ARGN})
  add_executable(${name} ${T_SOURCES})
  target_link_libraries(${name} PRIVATE crowdrl_test_util GTest::gtest_main ${T_LIBS}
                        crowdrl_warnings)
  gtest_discover_tests(${name} PROPERTIES LABELS ${label} TIMEOUT 300
                       DISCOVERY_TIMEOUT 60)
endfunction()

crowdrl_test(test_util_test unit SOURCES test_util_test.cc)
crowdrl_test(include_rules_test unit SOURCES include_rules_test.cc)
crowdrl_test(env_test unit
  SOURCES env/rng_test.cc env/orca_test.cc env/reward_test.cc env/crowd_env_test.cc
          env/env_batch_test.cc env/evaluate_test.cc env/trajectory_predictor_test.cc
  LIBS crowdrl_env crowdrl_common)
crowdrl_test(actor_test unit
  SOURCES actor/chunk_outbox_test.cc actor/weights_mailbox_test.cc
  LIBS crowdrl_actor_session)
crowdrl_test(proto_test unit
  SOURCES proto/learner_proto_test.cc
  LIBS crowdrl_proto)
crowdrl_test(common_test unit
  SOURCES common/csv_test.cc common/protocol_test.cc
          common/metrics_server_test.cc common/proto_json_test.cc
  LIBS crowdrl_common crowdrl_results_proto)
crowdrl_test(config_test unit
  SOURCES config/config_test.cc
  LIBS crowdrl_config)
crowdrl_test(configs_conformance_test unit
  SOURCES configs_conformance_test.cc
  LIBS crowdrl_config crowdrl_env crowdrl_predictor crowdrl_common)
crowdrl_test(hub_test unit
  SOURCES learner/hub_test.cc
  LIBS crowdrl_learner_service crowdrl_config crowdrl_env crowdrl_common)
crowdrl_test(learner_stats_test unit
  SOURCES learner/return_scaler_test.cc learner/run_directory_test.cc
  LIBS crowdrl_learner_service)
crowdrl_test(server_test unit
  SOURCES learner/server_test.cc
  LIBS crowdrl_learner_service crowdrl_config crowdrl_env crowdrl_common crowdrl_proto
       absl::strings)
crowdrl_test(policy_test unit
  SOURCES policy/networks_test.cc policy/gru_sequence_test.cc policy/rollout_test.cc
          policy/blas_guard_test.cc policy/packed_attention_test.cc
  LIBS crowdrl_policy crowdrl_learner_service crowdrl_config crowdrl_env crowdrl_common)
# policy/matmul.h as the machine is, and with oneDNN held to AVX2 (its AVX2
# kernels give the same products; "auto" falls back to OpenBLAS).
crowdrl_test(matmul_test unit
  SOURCES policy/matmul_test.cc
  LIBS crowdrl_policy crowdrl_config crowdrl_env crowdrl_common)
gtest_discover_tests(matmul_test TEST_PREFIX "isa_avx2:" PROPERTIES LABELS unit TIMEOUT 300
                     ENVIRONMENT ONEDNN_MAX_CPU_ISA=AVX2 DISCOVERY_TIMEOUT 60)
crowdrl_test(learner_test unit
  SOURCES learner/ppo_test.cc learner/flat_adam_test.cc learner/checkpoint_test.cc
          learner/batch_assembler_test.cc
  LIBS crowdrl_learner crowdrl_policy crowdrl_common)
crowdrl_test(predictor_test unit
  SOURCES predictor/gst_test.cc
  LIBS crowdrl_predictor crowdrl_config crowdrl_env crowdrl_common)
crowdrl_test(learning_test slow
  SOURCES learner/learning_test.cc
  LIBS crowdrl_learner crowdrl_policy crowdrl_env crowdrl_common)
crowdrl_test(cli_test integration
  SOURCES cli/crowdrl_cli_test.cc
  LIBS absl::strings)
add_dependencies(cli_test crowdrl)
crowdrl_test(eval_checkpoint_test integration
  SOURCES cli/eval_checkpoint_test.cc
  LIBS crowdrl_learner crowdrl_common absl::strings)
add_dependencies(eval_checkpoint_test crowdrl)
crowdrl_test(distributed_test integration
  SOURCES integration/distributed_test.cc
  LIBS crowdrl_config crowdrl_env crowdrl_common crowdrl_proto absl::strings)
add_dependencies(distributed_test crowdrl)
crowdrl_test(training_options_test integration
  SOURCES integration/training_options_test.cc
  LIBS absl::strings)
add_dependencies(training_options_test crowdrl)
crowdrl_test(predictor_cli_test integration
  SOURCES integration/predictor_cli_test.cc
  LIBS absl::strings)
add_dependencies(predictor_cli_test crowdrl)
crowdrl_test(equivalence_test integration
  SOURCES integration/equivalence_test.cc
  LIBS crowdrl_learner crowdrl_common absl::strings)
add_dependencies(equivalence_test crowdrl)
crowdrl_test(metrics_test integration
  SOURCES integration/metrics_test.cc
  LIBS absl::strings)
add_dependencies(metrics_test crowdrl)
crowdrl_test(experiments_test unit
  SOURCES experiments/grid_test.cc experiments/render_test.cc experiments/report_test.cc
  LIBS crowdrl_experiments crowdrl_config crowdrl_env crowdrl_common absl::strings)
crowdrl_test(experiments_cli_test integration
  SOURCES integration/experiments_cli_test.cc
  LIBS absl::strings)
add_dependencies(experiments_cli_test crowdrl)
crowdrl_test(deploy_files_test integration
  SOURCES deploy/deploy_files_test.cc
  LIBS absl::strings)
add_dependencies(deploy_files_test crowdrl)
crowdrl_test(multihost_test integration
  SOURCES integration/multihost_test.cc
  LIBS absl::strings)
add_dependencies(multihost_test crowdrl)
crowdrl_test(faults_test integration
  SOURCES integration/faults_test.cc
  LIBS crowdrl_config crowdrl_env crowdrl_common crowdrl_proto absl::strings)
add_dependencies(faults_test crowdrl)
crowdrl_test(security_test integration
  SOURCES integration/security_test.cc
  LIBS crowdrl_config crowdrl_env crowdrl_common crowdrl_proto absl::strings)
add_dependencies(security_test crowdrl)
crowdrl_test(hostile_test integration
  SOURCES integration/hostile_test.cc
  LIBS crowdrl_config crowdrl_env crowdrl_common crowdrl_proto absl::strings)
add_dependencies(hostile_test crowdrl)

add_subdirectory(fuzz)

# Clang's thread-safety analysis over every file whose shared state is
# guarded by a lock (common/mutex.h, ABSL_GUARDED_BY): a member touched
# without its lock, or a path that leaves a lock held, fails this test. GCC
# ignores the annotations, so this runs where clang++ is installed (not part
# of the install step: see docs/development.md).
find_program(CROWDRL_CLANGXX NAMES clang++ clang++-16 clang++-15 clang++-14)
if(CROWDRL_CLANGXX)
  set(CROWDRL_THREAD_SAFETY_INCLUDES -I${PROJECT_SOURCE_DIR} -I${PROJECT_BINARY_DIR}/proto)
  get_target_property(CROWDRL_EIGEN_INCLUDES Eigen3::Eigen INTERFACE_INCLUDE_DIRECTORIES)
  foreach(dir ${TORCH_INCLUDE_DIRS} ${CROWDRL_EIGEN_INCLUDES})
    # /usr/include is searched anyway; naming it again breaks libstdc++'s
    # #include_next.
    if(NOT dir STREQUAL "/usr/include")
      list(APPEND CROWDRL_THREAD_SAFETY_INCLUDES -isystem ${dir})
    endif()
  endforeach()
  foreach(src actor/actor.cc actor/actor_metrics.cc actor/chunk_outbox.cc
              actor/weights_mailbox.cc cli/grid_command.cc learner/hub.cc learner/learner.cc
              learner/learner_files.cc
              learner/learner_metrics.cc learner/server.cc learner/policy_stream.cc)
    add_test(NAME ThreadSafety.${src}
             COMMAND ${CROWDRL_CLANGXX} -std=c++17 -fsyntax-only -Wthread-safety
                     -Werror=thread-safety ${CROWDRL_THREAD_SAFETY_INCLUDES}
                     ${PROJECT_SOURCE_DIR}/${src})
    set_tests_properties(ThreadSafety.${src} PROPERTIES LABELS unit TIMEOUT 300)
  endforeach()
else()
  message(STATUS "clang++ not found: the ThreadSafety.* tests are not defined")
endif()

# An unfinished run carried to another directory and resumed there
# (scripts/carry_run.sh; docs/development.md, "Long runs across machines").
add_test(NAME CarryRun COMMAND ${PROJECT_SOURCE_DIR}/scripts/carry_run_test.sh
         WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
set_tests_properties(CarryRun PROPERTIES LABELS integration TIMEOUT 600
                     ENVIRONMENT CROWDRL_BIN=$<TARGET_FILE:crowdrl>)

# docs/results.md's tables are what `crowdrl report` makes of the committed
# result files (scripts/tables.sh --check); skipped (77) without ../shared.
add_test(NAME ResultsTables COMMAND ${PROJECT_SOURCE_DIR}/scripts/tables.sh --check
         WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
set_tests_properties(ResultsTables PROPERTIES LABELS integration TIMEOUT 300 SKIP_RETURN_CODE 77
                     ENVIRONMENT CROWDRL_BIN=$<TARGET_FILE:crowdrl>)

# The 10-minute soak with 4 actors (RSS / descriptor growth): slow suite.
add_test(NAME Soak COMMAND ${PROJECT_SOURCE_DIR}/scripts/soak.sh 600 4)
set_tests_properties(Soak PROPERTIES LABELS slow TIMEOUT 1500
                     ENVIRONMENT CROWDRL_BIN=$<TARGET_FILE:crowdrl>)

# The container image built with buildah and run for real (learner inside with
# actors outside, and the reverse; scripts/image_test.sh): slow suite, as the
# first build is a Release build of crowdrl inside the image. Skipped (77)
# without buildah or root.
add_test(NAME Image COMMAND ${PROJECT_SOURCE_DIR}/scripts/image_test.sh
         WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
set_tests_properties(Image PROPERTIES LABELS slow TIMEOUT 5400 SKIP_RETURN_CODE 77
                     ENVIRONMENT CROWDRL_BIN=$<TARGET_FILE:crowdrl>)
