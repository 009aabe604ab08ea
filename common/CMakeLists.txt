# Config loading and validation, status helpers, JSON output, files, stop
# signals, the tensor wire codec. Reads
# env/params.h (header-only passive structs) to convert the config.
file(READ ${PROJECT_SOURCE_DIR}/configs/default.textproto CROWDRL_DEFAULT_CONFIG)
configure_file(default_config.cc.in ${CMAKE_CURRENT_BINARY_DIR}/default_config.cc @ONLY)
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS
             ${PROJECT_SOURCE_DIR}/configs/default.textproto)

add_library(crowdrl_common
  config.cc
  csv.cc
  file_lock.cc
  files.cc
  json_writer.cc
  metrics.cc
  protocol.cc
  security.cc
  signals.cc
  tensor_codec.cc
  ${CMAKE_CURRENT_BINARY_DIR}/default_config.cc)
add_library(crowdrl::common ALIAS crowdrl_common)
target_include_directories(crowdrl_common PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(crowdrl_common
  PUBLIC crowdrl_proto absl::status absl::statusor absl::strings prometheus-cpp::pull
  PRIVATE crowdrl_warnings)
