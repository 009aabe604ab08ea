# Google Benchmark programs (speed goals are checked here, never in tests).
add_executable(env_bench env_bench.cc)
target_link_libraries(env_bench PRIVATE crowdrl_env benchmark::benchmark crowdrl_warnings)
