# crowdrl.v1 messages. The gRPC services join here with the distributed learner.
add_library(crowdrl_proto crowdrl/v1/config.proto)
add_library(crowdrl::proto ALIAS crowdrl_proto)
protobuf_generate(TARGET crowdrl_proto LANGUAGE cpp
                  IMPORT_DIRS ${CMAKE_CURRENT_SOURCE_DIR}
                  PROTOC_OUT_DIR ${CMAKE_CURRENT_BINARY_DIR})
target_include_directories(crowdrl_proto PUBLIC ${CMAKE_CURRENT_BINARY_DIR})
target_link_libraries(crowdrl_proto PUBLIC protobuf::libprotobuf)
