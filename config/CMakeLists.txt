# The run config: the embedded default (configs/default.textproto), text-format
# files, --set overrides, validation, and the conversion to env/'s parameter
# structs. Links protobuf and env only, no gRPC or Prometheus, so anything
# that needs a config (a test, a fuzzer, the experiments) does not pull the
# network stack.
file(READ ${PROJECT_SOURCE_DIR}/configs/default.textproto CROWDRL_DEFAULT_CONFIG)
configure_file(default_config.cc.in ${CMAKE_CURRENT_BINARY_DIR}/default_config.cc @ONLY)
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS
             ${PROJECT_SOURCE_DIR}/configs/default.textproto)

add_library(crowdrl_config config.cc enum_spelling.cc env_params.cc
  ${CMAKE_CURRENT_BINARY_DIR}/default_config.cc)
add_library(crowdrl::config ALIAS crowdrl_config)
target_include_directories(crowdrl_config PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(crowdrl_config
  PUBLIC crowdrl_config_proto crowdrl_env absl::status absl::statusor absl::strings
  PRIVATE crowdrl_warnings)
