# The crowdrl binary.
add_executable(crowdrl
  main.cc
  bench_commands.cc
  eval_command.cc
  experiment_commands.cc
  flags.cc
  grid_command.cc
  local_run.cc
  output.cc
  process.cc
  sim_commands.cc
  train_commands.cc)
target_include_directories(crowdrl PRIVATE ${PROJECT_SOURCE_DIR})
target_link_libraries(crowdrl PRIVATE
  crowdrl_config crowdrl_common crowdrl_env crowdrl_policy crowdrl_learner crowdrl_actor
  crowdrl_experiments
  absl::flags absl::flags_parse absl::flags_usage absl::flags_reflection
  absl::str_format
  crowdrl_warnings)
