# crowdrl.v1 messages in three targets: crowdrl_config_proto (the run config,
# protobuf only, so config/ builds without gRPC), crowdrl_results_proto (the
# result files, protobuf only) and crowdrl_proto (the actor-learner service
# and the health service, gRPC).
find_package(gRPC CONFIG REQUIRED)
add_library(crowdrl_config_proto crowdrl/v1/config.proto)
protobuf_generate(TARGET crowdrl_config_proto LANGUAGE cpp
                  IMPORT_DIRS ${CMAKE_CURRENT_SOURCE_DIR}
                  PROTOC_OUT_DIR ${CMAKE_CURRENT_BINARY_DIR})
target_include_directories(crowdrl_config_proto PUBLIC ${CMAKE_CURRENT_BINARY_DIR})
target_link_libraries(crowdrl_config_proto PUBLIC protobuf::libprotobuf)

add_library(crowdrl_results_proto crowdrl/v1/results.proto)
protobuf_generate(TARGET crowdrl_results_proto LANGUAGE cpp
                  IMPORT_DIRS ${CMAKE_CURRENT_SOURCE_DIR}
                  PROTOC_OUT_DIR ${CMAKE_CURRENT_BINARY_DIR})
target_include_directories(crowdrl_results_proto PUBLIC ${CMAKE_CURRENT_BINARY_DIR})
target_link_libraries(crowdrl_results_proto PUBLIC protobuf::libprotobuf)

add_library(crowdrl_proto crowdrl/v1/learner.proto grpc/health/v1/health.proto)
add_library(crowdrl::proto ALIAS crowdrl_proto)
protobuf_generate(TARGET crowdrl_proto LANGUAGE cpp
                  IMPORT_DIRS ${CMAKE_CURRENT_SOURCE_DIR}
                  PROTOC_OUT_DIR ${CMAKE_CURRENT_BINARY_DIR})
protobuf_generate(TARGET crowdrl_proto LANGUAGE grpc
                  GENERATE_EXTENSIONS .grpc.pb.h .grpc.pb.cc
                  PLUGIN "protoc-gen-grpc=$<TARGET_FILE:gRPC::grpc_cpp_plugin>"
                  IMPORT_DIRS ${CMAKE_CURRENT_SOURCE_DIR}
                  PROTOC_OUT_DIR ${CMAKE_CURRENT_BINARY_DIR})
target_include_directories(crowdrl_proto PUBLIC ${CMAKE_CURRENT_BINARY_DIR})
target_link_libraries(crowdrl_proto PUBLIC crowdrl_config_proto protobuf::libprotobuf gRPC::grpc++)
