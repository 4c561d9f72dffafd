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
