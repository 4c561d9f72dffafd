include(GoogleTest)

# Unit tests, one folder per library folder (common/<dir> -> unit/<dir>; blf_rec: services/).
add_executable(unit_tests
  unit/model/model_test.cpp unit/model/motors_sensors_test.cpp
  unit/control/mixer_test.cpp unit/control/attitude_test.cpp unit/control/control_misc_test.cpp
  unit/control/blf_identity_test.cpp
  unit/control/thrust_set_test.cpp unit/control/halfspace_projection_test.cpp
  unit/control/safety_filter_test.cpp unit/control/state_predictor_test.cpp
  unit/control/cascaded_attitude_test.cpp
  unit/estimation/cv_kalman_test.cpp unit/estimation/force_disturbance_observer_test.cpp
  unit/estimation/state_estimator_test.cpp
  unit/scenario/scenario_test.cpp
  unit/scenario/params_test.cpp unit/scenario/vehicles_test.cpp
  unit/fault/fault_model_test.cpp
  unit/sim/metrics_test.cpp
  unit/mcap/mcap_test.cpp
  unit/node/topology_test.cpp unit/node/node_links_test.cpp unit/node/inprocess_executor_test.cpp
  unit/node/input_check_test.cpp unit/node/multi_vehicle_test.cpp
  unit/nodes/nodes_test.cpp
  unit/runtime/rate_limit_test.cpp unit/runtime/loop_stats_test.cpp
  unit/services/service_test.cpp unit/services/bridge_scene_test.cpp
  unit/services/ros2_types_test.cpp unit/services/outputs_test.cpp
  unit/blf_rec/commands_test.cpp
)
target_link_libraries(unit_tests PRIVATE blf_node blf_scenario blf_mcap blf_rec_commands blf_service
                                         blf_bridge_scene blf_ros2 GTest::gtest_main blf_warnings)
target_compile_definitions(unit_tests PRIVATE
  BLF_SCENARIO_DIR="${PROJECT_SOURCE_DIR}/deploy/scenarios")
gtest_discover_tests(unit_tests DISCOVERY_TIMEOUT 60)

# libFuzzer on the MCAP reader and recover(): built with clang by the script (the main build uses
# g++), a bounded run on seeds from our writer; stops by itself.
add_test(NAME fuzz.mcap_reader COMMAND ${PROJECT_SOURCE_DIR}/tests/fuzz/run_fuzz.sh ${CMAKE_BINARY_DIR}/fuzz)
set_tests_properties(fuzz.mcap_reader PROPERTIES LABELS fuzz TIMEOUT 180
                     ENVIRONMENT "FUZZ_SECONDS=60;FUZZ_BUDGET=150" RESOURCE_LOCK blf_fuzz_dir)
# The same on blf_rec's info, export (CDR decoding by the recorded schema into CSV) and recover
# (services/blf_rec/commands.hpp). Shares build/fuzz with the test above, hence the lock.
add_test(NAME fuzz.blf_rec
         COMMAND ${PROJECT_SOURCE_DIR}/tests/fuzz/run_fuzz.sh ${CMAKE_BINARY_DIR}/fuzz blf_rec)
set_tests_properties(fuzz.blf_rec PROPERTIES LABELS fuzz TIMEOUT 180
                     ENVIRONMENT "FUZZ_SECONDS=60;FUZZ_BUDGET=150" RESOURCE_LOCK blf_fuzz_dir)
# The CDR decoding of every topic at a reader: both vendors' decoders and ours agree, and the
# input checks pass no NaN (tests/fuzz/reader_cdr_fuzz.cpp).
add_test(NAME fuzz.reader_cdr
         COMMAND ${PROJECT_SOURCE_DIR}/tests/fuzz/run_fuzz.sh ${CMAKE_BINARY_DIR}/fuzz reader_cdr)
set_tests_properties(fuzz.reader_cdr PROPERTIES LABELS fuzz TIMEOUT 240
                     ENVIRONMENT "FUZZ_SECONDS=60;FUZZ_BUDGET=180" RESOURCE_LOCK blf_fuzz_dir)

# Scenario tests: the paper's claims on S1-S3, flown in-process.
add_executable(scenario_tests scenario/paper_scenarios_test.cpp)
target_link_libraries(scenario_tests PRIVATE blf_node GTest::gtest_main blf_warnings)
target_compile_definitions(scenario_tests PRIVATE
  BLF_SCENARIO_DIR="${PROJECT_SOURCE_DIR}/deploy/scenarios")
gtest_discover_tests(scenario_tests DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 120 LABELS scenario)
target_sources(scenario_tests PRIVATE scenario/modes_test.cpp scenario/faults_test.cpp
                                      scenario/real_vehicle_test.cpp
                                      scenario/safety_filter_test.cpp
                                      scenario/multi_vehicle_test.cpp)

# Integration tests: the executables, run as a user runs them.
add_executable(integration_tests integration/inprocess_runner_test.cpp
                                 integration/blf_rec_replay_test.cpp)
target_link_libraries(integration_tests PRIVATE nlohmann_json::nlohmann_json blf_mcap GTest::gtest_main
                                                blf_warnings)
target_compile_definitions(integration_tests PRIVATE
  BLF_SCENARIO_DIR="${PROJECT_SOURCE_DIR}/deploy/scenarios"
  BLF_INPROCESS_BIN="$<TARGET_FILE:blf_inprocess>" BLF_REC_BIN="$<TARGET_FILE:blf_rec>")
add_dependencies(integration_tests blf_inprocess blf_rec)
gtest_discover_tests(integration_tests DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 120 LABELS integration)

# Bus integration tests: real DDS on loopback for every (writer, reader) vendor pair, the
# type-mismatch reports, the raw CDR endpoints (record and replay), and the Fast DDS guard (each
# case in a fresh bus_guard_probe process).
# Domain 42; the vendor configs of deploy/dds pin all traffic to 127.0.0.1.
add_executable(bus_guard_probe integration/bus_guard_probe.cpp)
target_link_libraries(bus_guard_probe PRIVATE blf_bus blf_warnings)
add_executable(bus_tests integration/bus_test.cpp integration/bus_guard_test.cpp
                         integration/bus_mismatch_test.cpp integration/bus_cdr_test.cpp)
target_link_libraries(bus_tests PRIVATE blf_bus GTest::gtest_main blf_warnings)
target_compile_definitions(bus_tests PRIVATE
  BLF_GUARD_PROBE_BIN="$<TARGET_FILE:bus_guard_probe>"
  BLF_FASTDDS_PROFILE="${PROJECT_SOURCE_DIR}/deploy/dds/fastdds_loopback.xml")
add_dependencies(bus_tests bus_guard_probe)
# RESOURCE_LOCK: the cases share domain 42 and must not run concurrently under ctest -j.
gtest_discover_tests(bus_tests DISCOVERY_TIMEOUT 60
  PROPERTIES LABELS bus TIMEOUT 60 RESOURCE_LOCK blf_dds_domain_42)
# The loopback configurations for every discovered case. (gtest_discover_tests PROPERTIES
# ENVIRONMENT keeps only the first variable of a list on CMake 3.25: it re-splits the list at
# each of several expansions. A ctest include run after the discovered list is robust.)
set(BLF_BUS_TEST_ENV
  "FASTRTPS_DEFAULT_PROFILES_FILE=${PROJECT_SOURCE_DIR}/deploy/dds/fastdds_loopback.xml"
  "SKIP_DEFAULT_XML_FILE=1"
  "CYCLONEDDS_URI=file://${PROJECT_SOURCE_DIR}/deploy/dds/cyclonedds_loopback.xml")
# Gives every case gtest_discover_tests found in `target` the loopback configurations.
function(blf_loopback_env target)
  file(WRITE ${CMAKE_CURRENT_BINARY_DIR}/${target}_env.cmake
    "if(${target}_TESTS)\n"
    "  set_tests_properties(\${${target}_TESTS} PROPERTIES ENVIRONMENT \"${BLF_BUS_TEST_ENV}\")\n"
    "endif()\n")
  set_property(DIRECTORY APPEND PROPERTY TEST_INCLUDE_FILES
               ${CMAKE_CURRENT_BINARY_DIR}/${target}_env.cmake)
endfunction()
blf_loopback_env(bus_tests)

# The distributed executors with the test as the node's peers (real DDS, loopback, domain 43).
add_executable(executor_tests unit/services/executor_test.cpp)
target_link_libraries(executor_tests PRIVATE blf_service GTest::gtest_main blf_warnings)
target_compile_definitions(executor_tests PRIVATE
  BLF_SCENARIO_DIR="${PROJECT_SOURCE_DIR}/deploy/scenarios")
gtest_discover_tests(executor_tests DISCOVERY_TIMEOUT 60
  PROPERTIES LABELS bus TIMEOUT 60 RESOURCE_LOCK blf_dds_domain_43)
blf_loopback_env(executor_tests)

# The distributed system through deploy/launch.sh: real processes, real DDS, loopback only.
find_package(Python3 REQUIRED COMPONENTS Interpreter)
# One ctest per unittest method of tests/integration/<module>.py, named <label>.<Class.method>.
# Optional keywords: DIRECTORY (the module's folder, default integration) and ENVIRONMENT (more
# VAR=value entries).
function(blf_python_tests module label timeout)
  cmake_parse_arguments(PARSE_ARGV 3 arg "" "DIRECTORY" "ENVIRONMENT")
  if(NOT arg_DIRECTORY)
    set(arg_DIRECTORY integration)
  endif()
  foreach(t ${arg_UNPARSED_ARGUMENTS})
    add_test(NAME ${label}.${t}
             COMMAND ${Python3_EXECUTABLE} -m unittest -v ${module}.${t}
             WORKING_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR}/${arg_DIRECTORY})
    set(env "BLF_BIN_DIR=${CMAKE_BINARY_DIR}/services" ${arg_ENVIRONMENT})
    set_tests_properties(${label}.${t} PROPERTIES LABELS ${label} TIMEOUT ${timeout}
      ENVIRONMENT "${env}")
    # A wall-clock test measures periods and latencies: it gets the machine to itself, or
    # `ctest -j` puts another flight on its two cores and its timing assertions flake.
    if(t MATCHES "^RealTime")
      set_tests_properties(${label}.${t} PROPERTIES RUN_SERIAL TRUE)
    endif()
  endforeach()
endfunction()
set(BLF_PY_TESTS
  LockstepS1.test_fastdds LockstepS1.test_cyclonedds LockstepS1.test_mixed
  LockstepS2.test_fastdds LockstepS2.test_cyclonedds LockstepS2.test_mixed
  LockstepS3.test_fastdds LockstepS3.test_cyclonedds LockstepS3.test_mixed
  LockstepS3.test_exit_before_preassigned_time
  LockstepSafetyFilter.test_fastdds LockstepSafetyFilter.test_cyclonedds
  LockstepSafetyFilter.test_mixed
  RealTimeSafetyFilter.test_fastdds RealTimeSafetyFilter.test_cyclonedds
  LockstepRealVehicle.test_fastdds LockstepRealVehicle.test_cyclonedds
  LockstepRealVehicle.test_mixed
  RealTimeRealVehicle.test_fastdds RealTimeRealVehicle.test_cyclonedds
  RealTime.test_s1_rates_and_latency
  RealTimeScheduling.test_fifo_priority_and_pinning_take_effect
  LauncherFailures.test_crash_mid_run_names_service_and_leaves_nothing
  LauncherFailures.test_missing_service_times_out_naming_it
  LauncherFailures.test_bad_scenario_is_a_clear_error
  LauncherFailures.test_every_bad_file_and_bound_is_exit_2_before_anything_starts
  LauncherFailures.test_full_disk_is_one_clear_error_and_keeps_what_was_written
  LauncherFailures.test_ctrl_c_stops_everything
  LauncherFailures.test_sigterm_at_any_moment_leaves_no_process
  LauncherFailures.test_keystore_sh_interrupted_early_leaves_no_temporary_folder
  ServiceGuards.test_refuses_without_the_fast_dds_profile
  ServiceGuards.test_expect_must_be_the_scenarios_flight)
blf_python_tests(test_distributed distributed 400 ${BLF_PY_TESTS})
# One iox-roudi per machine: the shared-memory flights take turns.
blf_python_tests(test_distributed distributed 400
  LockstepSharedMemory.test_fastdds LockstepSharedMemory.test_cyclonedds
  LockstepSharedMemory.test_mixed)
set_tests_properties(distributed.LockstepSharedMemory.test_fastdds
  distributed.LockstepSharedMemory.test_cyclonedds distributed.LockstepSharedMemory.test_mixed
  distributed.LauncherFailures.test_sigterm_at_any_moment_leaves_no_process
  PROPERTIES RESOURCE_LOCK iox_roudi)

# Many vehicles on DDS (docs/multi_vehicle.md): four, bit for bit with in-process, per vendor,
# and on Fast DDS through its Discovery Server (docs/dds.md).
blf_python_tests(test_multi_vehicle distributed 400
  LockstepFleet.test_fastdds LockstepFleet.test_cyclonedds LockstepFleet.test_mixed
  LockstepFleet.test_fastdds_discovery_server LockstepFleet.test_vehicle_processes_mixed
  RealTimeVehicleProcesses.test_circle_swap_8
  VehicleProcessRefusals.test_what_one_process_per_vehicle_does_not_do_is_exit_2
  DiscoveryServer.test_without_a_working_server_nothing_is_discovered
  DiscoveryServer.test_refused_with_a_cyclone_dds_service
  FleetServices.test_a_service_flies_a_vehicle_of_the_scenario
  FleetServices.test_security_lets_the_peers_readers_read_the_others
  FleetServices.test_process_faults_are_refused_with_vehicles
  FleetServices.test_validate_names_the_vehicles)

# ServiceStatus: blf_status, the launcher's progress, the scenario digest check.
blf_python_tests(test_status distributed 120
  Status.test_blf_status_follows_every_service_through_a_run
  Status.test_plant_refuses_a_peer_that_resolved_another_scenario
  LauncherReadsStatus.test_progress_comes_from_the_plant_heartbeat)

# The paper's mode bit for bit: S1-S3 trajectories against digests of the project before the
# safety filter (docs/safety_filter.md).
blf_python_tests(test_paper_mode_golden scenario 120
  PaperModeGolden.test_s1_s2_s3_trajectories_are_bitwise_unchanged)

# deploy/generate_scenarios.py and deploy/safety_suite.py: deterministic generator, every file
# loads, fairness recomputed; 50 scenarios at 1213 rad/s, 20 ms state latency, safety filter on
# (docs/safety_filter.md).
blf_python_tests(test_safety_suite safety 300
  Generator.test_same_seed_gives_identical_bytes
  Generator.test_every_file_loads
  Generator.test_fairness_holds_on_the_output
  Suite.test_filter_on_at_1213_rad_s_and_20_ms
  Suite.test_real_vehicle)

# deploy/: the launcher documents every option.
add_test(NAME deploy.launch_help COMMAND ${CMAKE_COMMAND} -E env python3 ${PROJECT_SOURCE_DIR}/deploy/launch.py --help)
set_tests_properties(deploy.launch_help PROPERTIES LABELS deploy
  PASS_REGULAR_EXPRESSION "--vendor-of.*--mode.*--out|--out.*--mode.*--vendor-of")
# docs/scenario_schema.md's generated tables agree with the declared parameters.
add_test(NAME docs.scenario_schema_params
         COMMAND $<TARGET_FILE:blf_params> --check ${PROJECT_SOURCE_DIR}/docs/scenario_schema.md)
set_tests_properties(docs.scenario_schema_params PROPERTIES LABELS deploy)

# deploy/compose.py: the compose file comes from the manifest, and docker-compose accepts it.
add_test(NAME deploy.compose
         COMMAND ${Python3_EXECUTABLE} -m unittest -v test_compose
         WORKING_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR}/integration)
set_tests_properties(deploy.compose PROPERTIES LABELS deploy)

# deploy/plot_figures.py: the paper's figure set for a short in-process S3 run; bad input fails
# clearly.
add_test(NAME plots.figures
         COMMAND ${Python3_EXECUTABLE} -m unittest -v test_plot_figures
         WORKING_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR}/integration)
set_tests_properties(plots.figures PROPERTIES LABELS plots TIMEOUT 300
  ENVIRONMENT "BLF_BIN_DIR=${CMAKE_BINARY_DIR}/services")

# deploy/plot_real_vehicle.py: the figures of docs/real_vehicle.md from short flights.
add_test(NAME plots.real_vehicle
         COMMAND ${Python3_EXECUTABLE} -m unittest -v test_plot_real_vehicle
         WORKING_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR}/integration)
set_tests_properties(plots.real_vehicle PROPERTIES LABELS plots TIMEOUT 300
  ENVIRONMENT "BLF_BIN_DIR=${CMAKE_BINARY_DIR}/services")

# Faults in the seam through the real processes: a faulty lockstep flight is the in-process one,
# bit for bit; failsafe transitions on ServiceStatus; wall-clock latency in real time; crash and
# restart mid-flight.
blf_python_tests(test_faults faults 300
  LockstepFaults.test_flight_is_safe_and_bitwise_the_inprocess_one
  LockstepFaults.test_fault_counters_match_the_inprocess_run
  LockstepFaults.test_failsafe_goes_out_on_service_status
  RealTimeFaults.test_wall_clock_latency_shows_in_the_input_age
  CrashRestart.test_position_control_gap_is_covered_by_level_hover
  CrashRestart.test_attitude_control_gap_is_covered_by_the_mixer_hover
  CrashRestart.test_mixer_gap_holds_the_last_rotor_command
  CrashRestart.test_state_estimator_gap_is_covered_by_the_mixer_hover
  CrashRestart.test_perception_gap_longer_than_the_track_limit_holds
  HungService.test_stopped_mixer_trips_the_actuator_watchdog_and_the_heartbeat_check)
# Hostile writers on the domain (services/blf_rogue): refused and counted at the readers, the
# lockstep flight bitwise unaffected, the real-time one safe (docs/faults.md, Validated inputs).
blf_python_tests(test_inputs faults 300
  RogueWriters.test_lockstep_flight_is_bitwise_unaffected
  RogueWriters.test_an_impossible_goal_is_refused_and_the_flight_does_not_start
  RogueWriters.test_realtime_flight_stays_safe
  BitFlips.test_lockstep_flight_ends_and_no_service_crashes
  BitFlips.test_realtime_flight_ends_and_no_service_crashes)
# DDS-Security (docs/security.md): deploy/keystore.sh, secure flights on each vendor with
# rogues refused, no socket outside loopback, and the mixed-vendor refusal with its reason.
blf_python_tests(test_security security 300
  Keystore.test_layout_is_sros2_like_and_every_document_is_signed_by_the_ca
  Keystore.test_only_the_topology_writer_may_publish_a_control_topic
  Keystore.test_protection_follows_the_governance_table
  Keystore.test_bad_use_is_exit_2_and_an_existing_keystore_is_kept
  SecureFlight.test_fastdds_refuses_every_rogue_and_flies_bitwise
  SecureFlight.test_cyclonedds_refuses_every_rogue_and_records_the_flight
  Sockets.test_fastdds_binds_only_loopback
  Sockets.test_cyclonedds_binds_only_loopback
  MixedVendors.test_launcher_refuses_a_secure_flight_on_both_vendors
  MixedVendors.test_a_cyclone_writer_and_a_fastdds_reader_still_never_authenticate)
# The live bridge (docs/bridge.md): headless Foxglove clients (tests/mcap_check, node) against
# the recording, a stalled client, the live page in headless Chromium, and a busy port.
blf_python_tests(test_bridge bridge 300
  Bridge.test_fastdds_stream_equals_the_recording
  Bridge.test_a_cyclone_bridge_on_a_fastdds_flight
  Bridge.test_a_stalled_client_loses_frames_not_the_flight
  Bridge.test_live_page_shows_the_flight_in_chromium
  Bridge.test_nobody_watching_means_no_reader
  Bridge.test_a_port_in_use_is_a_clear_error)
# The ROS 2 mirror on the wire (docs/ros2.md): discovery names, QoS and type hashes, payloads
# decoded with @foxglove/rosmsg2-serialization, across vendors.
blf_python_tests(test_ros2_mirror bridge 300
  Ros2Mirror.test_fastdds_mirror_seen_from_cyclonedds
  Ros2Mirror.test_cyclonedds_mirror_seen_from_fastdds
  Ros2Mirror.test_without_a_ros_reader_the_mirror_reads_nothing
  Ros2Mirror.test_secure_flights_refuse_the_mirror_with_the_reason
  TypeHashes.test_the_hash_function_gives_what_ros2_generates)
blf_python_tests(test_fault_matrix faults 300 FaultMatrix.test_small_grid
                 FaultMatrix.test_bad_input_is_a_clear_error)

# Recording to MCAP and blf_rec (info, export, recover, replay), through the real processes.
set(BLF_REC_TESTS
  Recording.test_every_topic_recorded_without_gaps
  Recording.test_info_lists_topics_counts_and_duration
  Recording.test_lockstep_log_time_is_simulated_time
  Recording.test_latency_per_topic_from_the_stamps
  Recording.test_recording_carries_the_scenario_every_service_flew
  Recording.test_export_matches_what_the_plant_published
  Recording.test_foreign_and_truncated_files_are_clear_errors
  FleetRecording.test_every_vehicle_recorded_to_the_end
  KilledRecorder.test_sigkill_loses_at_most_the_last_flush_interval
  KilledRecorder.test_recorder_fatal_stops_the_flight
  RealTimeRecording.test_nothing_dropped_at_full_rate
  Replay.test_lockstep_replay_into_position_control_is_bitwise)
blf_python_tests(test_recording recording 300 ${BLF_REC_TESTS})

# The recordings checked independently with Foxglove's own readers (tests/mcap_check, node; the
# JS packages come from deploy/setup.sh): S1 on both vendors, every message decoded from the IDL
# in the file, counts and the plant's trajectory; a corrupted copy must be rejected.
add_test(NAME recording.npm_check
         COMMAND ${Python3_EXECUTABLE} -m unittest -v test_mcap_npm
         WORKING_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR}/integration)
set_tests_properties(recording.npm_check PROPERTIES
  LABELS recording TIMEOUT 300
  ENVIRONMENT "BLF_BIN_DIR=${CMAKE_BINARY_DIR}/services")

# Packet-level faults (docs/faults.md): the services split over two network namespaces joined by
# a veth pair, packets delayed or dropped by nfq_delay on an iptables NFQUEUE (this kernel has no
# netem). Needs root (CAP_NET_ADMIN), iproute2, iptables and libnetfilter-queue (deploy/setup.sh).
# Without the library nfq_delay is not built and the tests fail saying so: they never skip.
find_package(PkgConfig)
if(PkgConfig_FOUND)
  pkg_check_modules(NFQ IMPORTED_TARGET libnetfilter_queue)
endif()
set(BLF_NFQ_DELAY "")
if(NFQ_FOUND)
  add_executable(nfq_delay netns/nfq_delay.cpp)
  target_link_libraries(nfq_delay PRIVATE PkgConfig::NFQ CLI11::CLI11 nlohmann_json::nlohmann_json
                                          blf_warnings)
  set(BLF_NFQ_DELAY $<TARGET_FILE:nfq_delay>)
else()
  message(STATUS "libnetfilter_queue not found: nfq_delay not built, the netns tests will fail "
                 "(deploy/setup.sh installs libnetfilter-queue-dev)")
endif()
set(BLF_NETNS_TESTS
  NfqDelay.test_udp_packets_are_held_for_the_delay
  NfqDelay.test_seeded_loss_drops_the_same_packets
  NetnsGuard.test_veth_profile_is_refused_outside_the_namespaces
  NetnsGuard.test_inside_a_namespace_only_its_own_isolated_addresses
  PacketDelay.test_cyclonedds
  PacketDelay.test_fastdds)
blf_python_tests(test_netns netns 60 ${BLF_NETNS_TESTS}
  DIRECTORY netns ENVIRONMENT "BLF_NFQ_DELAY=${BLF_NFQ_DELAY}")
# Each test has its own namespaces (named by PID), but one measures latency: not side by side.
# Four vehicles on three hosts (docs/multi_vehicle.md): 20 services across a bridge.
# Fast DDS's Discovery Server across two hosts (docs/dds.md).
blf_python_tests(test_netns netns 240 MultiHost.test_four_vehicles_on_three_hosts_with_a_cut
  HostCutOff.test_a_cut_off_vehicle_and_the_other_both_hold
  DiscoveryServerHosts.test_two_hosts_discover_through_the_server
  DIRECTORY netns ENVIRONMENT "BLF_NFQ_DELAY=${BLF_NFQ_DELAY}")
foreach(t ${BLF_NETNS_TESTS} MultiHost.test_four_vehicles_on_three_hosts_with_a_cut
          HostCutOff.test_a_cut_off_vehicle_and_the_other_both_hold
          DiscoveryServerHosts.test_two_hosts_discover_through_the_server)
  set_tests_properties(netns.${t} PROPERTIES RESOURCE_LOCK blf_netns)
endforeach()
# A real-time flight: the machine to itself (as the RealTime tests).
set_tests_properties(netns.HostCutOff.test_a_cut_off_vehicle_and_the_other_both_hold
  PROPERTIES RUN_SERIAL TRUE)
