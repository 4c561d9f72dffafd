add_executable(blf_bench blf_bench.cpp)
target_link_libraries(blf_bench PRIVATE blf_sim benchmark::benchmark blf_warnings)
target_compile_definitions(blf_bench PRIVATE
  BLF_SCENARIO_DIR="${PROJECT_SOURCE_DIR}/deploy/scenarios")
