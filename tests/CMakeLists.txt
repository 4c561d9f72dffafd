include(GoogleTest)

# Unit tests of the pure library and the scenario loader.
add_executable(unit_tests
  unit/scenario_test.cpp
  unit/model_test.cpp unit/mixer_test.cpp unit/attitude_test.cpp unit/control_misc_test.cpp
  unit/blf_identity_test.cpp
)
target_link_libraries(unit_tests PRIVATE blf_sim blf_scenario GTest::gtest_main blf_warnings)
target_compile_definitions(unit_tests PRIVATE
  BLF_SCENARIO_DIR="${PROJECT_SOURCE_DIR}/deploy/scenarios")
gtest_discover_tests(unit_tests DISCOVERY_TIMEOUT 60)

# Scenario tests: the paper's claims on S1-S3, flown in-process.
add_executable(scenario_tests scenario/paper_scenarios_test.cpp)
target_link_libraries(scenario_tests PRIVATE blf_sim GTest::gtest_main blf_warnings)
target_compile_definitions(scenario_tests PRIVATE
  BLF_SCENARIO_DIR="${PROJECT_SOURCE_DIR}/deploy/scenarios")
gtest_discover_tests(scenario_tests DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 120 LABELS scenario)
target_sources(scenario_tests PRIVATE scenario/modes_test.cpp)

# Integration tests: the executables, run as a user runs them.
add_executable(integration_tests integration/inprocess_runner_test.cpp)
target_link_libraries(integration_tests PRIVATE nlohmann_json::nlohmann_json GTest::gtest_main
                                                blf_warnings)
target_compile_definitions(integration_tests PRIVATE
  BLF_SCENARIO_DIR="${PROJECT_SOURCE_DIR}/deploy/scenarios"
  BLF_INPROCESS_BIN="$<TARGET_FILE:blf_inprocess>")
add_dependencies(integration_tests blf_inprocess)
gtest_discover_tests(integration_tests DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 120 LABELS integration)
