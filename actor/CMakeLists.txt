# The actor: env batch, local inference, chunks, the gRPC client.
add_library(crowdrl_actor actor.cc)
add_library(crowdrl::actor ALIAS crowdrl_actor)
target_include_directories(crowdrl_actor PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(crowdrl_actor
  PUBLIC absl::status
  PRIVATE crowdrl_policy crowdrl_env crowdrl_common crowdrl_proto torch
          absl::strings absl::str_format crowdrl_warnings)
