# The actor, in two targets so its session parts are tested without LibTorch:
# crowdrl_actor_session — the gRPC client, the weights mailbox, the chunk
#   outbox (unacked chunks, credits, resends) and the metrics;
# crowdrl_actor — the process: envs, local inference, sessions out of those parts.
add_library(crowdrl_actor_session
  actor_metrics.cc
  chunk_outbox.cc
  learner_client.cc
  weights_mailbox.cc)
target_include_directories(crowdrl_actor_session PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(crowdrl_actor_session
  PUBLIC crowdrl_common crowdrl_proto absl::synchronization absl::time absl::statusor
  PRIVATE absl::strings crowdrl_warnings)

add_library(crowdrl_actor actor.cc)
add_library(crowdrl::actor ALIAS crowdrl_actor)
target_include_directories(crowdrl_actor PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(crowdrl_actor
  PUBLIC absl::status
  PRIVATE crowdrl_actor_session crowdrl_policy crowdrl_config crowdrl_env crowdrl_common crowdrl_proto
          crowdrl_results_proto torch
          absl::strings absl::str_format absl::synchronization crowdrl_warnings)
