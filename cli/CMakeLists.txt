# The crowdrl binary.
add_executable(crowdrl
  main.cc
  bench_commands.cc
  checkpoint_config.cc
  eval_command.cc
  export_command.cc
  experiment_commands.cc
  flags.cc
  grid_command.cc
  local_run.cc
  output.cc
  predictor_commands.cc
  process.cc
  sim_commands.cc
  train_commands.cc
  version.cc
  ${CMAKE_CURRENT_BINARY_DIR}/git_describe.cc)
target_include_directories(crowdrl PRIVATE ${PROJECT_SOURCE_DIR})
set_source_files_properties(version.cc PROPERTIES
  COMPILE_DEFINITIONS CROWDRL_VERSION="${PROJECT_VERSION}")

# git_describe.cc: the commit `crowdrl --version` names, rewritten at build
# time only when it changed (one small file recompiles, the binary relinks).
# Image builds have no .git and pass the name in CROWDRL_GIT_DESCRIBE.
set(CROWDRL_GIT_DESCRIBE "" CACHE STRING
    "Commit name for crowdrl --version (empty: git describe --always --dirty)")
add_custom_target(crowdrl_git_describe
  COMMAND ${CMAKE_COMMAND} -DSOURCE_DIR=${PROJECT_SOURCE_DIR}
          -DINPUT=${CMAKE_CURRENT_SOURCE_DIR}/git_describe.cc.in
          -DOUTPUT=${CMAKE_CURRENT_BINARY_DIR}/git_describe.cc
          -DDESCRIBE=${CROWDRL_GIT_DESCRIBE}
          -P ${CMAKE_CURRENT_SOURCE_DIR}/git_describe.cmake
  BYPRODUCTS ${CMAKE_CURRENT_BINARY_DIR}/git_describe.cc
  VERBATIM)
add_dependencies(crowdrl crowdrl_git_describe)
target_link_libraries(crowdrl PRIVATE
  crowdrl_config crowdrl_common crowdrl_env crowdrl_policy crowdrl_predictor crowdrl_learner
  crowdrl_actor
  crowdrl_experiments
  absl::flags absl::flags_parse absl::flags_usage absl::flags_reflection
  absl::str_format
  crowdrl_warnings)
