# The learned trajectory predictor (env.predictor "gst"): the GST model, its
# file format and env::TrajectoryPredictor adapter, trajectory collection,
# training and evaluation. LibTorch; env/ only sees the interface.
add_library(crowdrl_predictor gst_inference.cc gst_model.cc gst_predictor.cc trajectories.cc training.cc)
add_library(crowdrl::predictor ALIAS crowdrl_predictor)
target_include_directories(crowdrl_predictor PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(crowdrl_predictor
  PUBLIC torch crowdrl_env crowdrl_policy crowdrl_common absl::status absl::statusor absl::strings
  PRIVATE crowdrl_warnings)
