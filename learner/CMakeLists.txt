# The learner: PPO, rollouts, checkpoints, the in-process training loop, and
# the distributed learner. crowdrl_learner_service (gRPC server, hub, chunk
# validation) has no LibTorch, so it builds fast and fuzzes alone.
add_library(crowdrl_learner_service chunk_validation.cc hub.cc learner_metrics.cc
  best_tracker.cc return_scaler.cc run_directory.cc server.cc policy_stream.cc)
target_include_directories(crowdrl_learner_service PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(crowdrl_learner_service
  PUBLIC crowdrl_common crowdrl_proto crowdrl_results_proto absl::status absl::statusor
         absl::synchronization
         absl::time
  PRIVATE absl::strings absl::str_format crowdrl_warnings)

add_library(crowdrl_learner batch_assembler.cc best_checkpoint.cc checkpoint.cc flat_adam.cc learner.cc learner_files.cc
  local_trainer.cc op_profile.cc ppo.cc
  validation.cc)
add_library(crowdrl::learner ALIAS crowdrl_learner)
target_include_directories(crowdrl_learner PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(crowdrl_learner
  PUBLIC crowdrl_learner_service crowdrl_policy crowdrl_config crowdrl_env crowdrl_common torch
  PRIVATE absl::str_format absl::strings crowdrl_warnings)
