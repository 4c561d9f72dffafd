add_executable(blf_bench blf_bench.cpp safety_filter_bench.cpp)
target_link_libraries(blf_bench PRIVATE blf_node benchmark::benchmark blf_warnings)
target_compile_definitions(blf_bench PRIVATE
  BLF_SCENARIO_DIR="${PROJECT_SOURCE_DIR}/deploy/scenarios")

# One-hop latency of the bus seam, ping/pong in two processes (bench/run_benchmarks.sh).
add_executable(blf_bus_latency bus_latency.cpp)
target_link_libraries(blf_bus_latency PRIVATE blf_bus blf_runtime blf_warnings)

# Offered load for the recorder throughput benchmark (bench/recorder_throughput.py).
add_executable(blf_rec_load recorder_load.cpp)
target_link_libraries(blf_rec_load PRIVATE blf_bus blf_runtime blf_service blf_warnings)
