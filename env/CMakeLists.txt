# The crowd simulator. Depends on Eigen and abseil only (no protobuf, gRPC or
# torch): this is the part other researchers reuse on its own.
add_library(crowdrl_env
  crowd_env.cc
  crowd_env_observation.cc
  env_batch.cc
  evaluate.cc
  orca.cc
  orca_query.cc
  reward.cc
  rng.cc
  robot_policy.cc
  seeds.cc
  trajectory_predictor.cc)
add_library(crowdrl::env ALIAS crowdrl_env)
target_include_directories(crowdrl_env PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(crowdrl_env
  PUBLIC Eigen3::Eigen absl::status absl::statusor absl::strings Threads::Threads
  PRIVATE crowdrl_warnings)
