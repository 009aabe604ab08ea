# Experiments: grid expansion and resume decisions, reading run results,
# aggregate tables, SVG figures (curves, heatmaps, episodes, risk fields) and
# reports. No LibTorch: learned policies come in through env::RobotPolicy.
add_library(crowdrl_experiments
  grid.cc
  grid_results.cc
  paper_tables.cc
  render.cc
  report.cc
  report_grid.cc
  report_parts.cc
  results.cc
  svg.cc)
add_library(crowdrl::experiments ALIAS crowdrl_experiments)
target_include_directories(crowdrl_experiments PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(crowdrl_experiments
  PUBLIC crowdrl_config crowdrl_common crowdrl_env crowdrl_results_proto absl::status
         absl::statusor absl::strings absl::str_format protobuf::libprotobuf
  PRIVATE crowdrl_warnings)
