# PPO, rollouts, checkpoints and the in-process training loop. The gRPC
# server joins here with the distributed actor-learner.
add_library(crowdrl_learner checkpoint.cc local_trainer.cc ppo.cc)
add_library(crowdrl::learner ALIAS crowdrl_learner)
target_include_directories(crowdrl_learner PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(crowdrl_learner
  PUBLIC crowdrl_policy crowdrl_env crowdrl_common torch
  PRIVATE absl::str_format crowdrl_warnings)
