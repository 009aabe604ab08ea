# What every part shares below the run config: status helpers, CSV and JSON
# output (JsonWriter; proto_json for the result files' schema), files and
# locks, stop signals, the tensor wire codec, the learner protocol helpers,
# the Prometheus endpoint and gRPC credentials. Knows nothing of env/ or the
# config (config/).
add_library(crowdrl_common
  csv.cc
  file_lock.cc
  files.cc
  json_writer.cc
  metrics.cc
  protocol.cc
  proto_json.cc
  security.cc
  signals.cc
  tensor_codec.cc)
add_library(crowdrl::common ALIAS crowdrl_common)
target_include_directories(crowdrl_common PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(crowdrl_common
  PUBLIC crowdrl_proto absl::status absl::statusor absl::strings prometheus-cpp::pull
  PRIVATE crowdrl_warnings)
