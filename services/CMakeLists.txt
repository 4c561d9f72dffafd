add_executable(blf_inprocess inprocess_runner/main.cpp inprocess_runner/outputs.cpp)
target_link_libraries(blf_inprocess PRIVATE blf_sim CLI11::CLI11 nlohmann_json::nlohmann_json
                                            spdlog::spdlog blf_warnings)
