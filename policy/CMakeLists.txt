# LibTorch networks and inference, shared by actors and the learner.
add_library(crowdrl_policy
  allocator.cc blas_guard.cc chunk_codec.cc gru_sequence.cc inference_step.cc
  learned_robot_policy.cc matmul.cc matmul_metrics.cc networks.cc packed_attention.cc policy.cc rollout.cc small_bmm.cc
  weights.cc)
add_library(crowdrl::policy ALIAS crowdrl_policy)
target_include_directories(crowdrl_policy PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(crowdrl_policy
  PUBLIC torch crowdrl_config crowdrl_common crowdrl_env absl::status absl::statusor
  PRIVATE crowdrl_warnings crowdrl_dnnl ${CMAKE_DL_LIBS})
# Every binary that links the policy gets matmul.o and blas_guard.o (the BLAS
# wrappers LibTorch's calls bind to; policy/matmul.h, policy/blas_guard.h),
# even when nothing in it calls them by name.
target_link_options(crowdrl_policy INTERFACE "LINKER:--undefined=sgemm_")
