# The pure library: Eigen in, Eigen out. No DDS, no clocks, no I/O.
add_library(blf_model model/signal.cpp model/rotation.cpp model/quadrotor.cpp model/sensors.cpp)
target_include_directories(blf_model PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(blf_model PUBLIC Eigen3::Eigen PRIVATE blf_warnings)

add_library(blf_control
  control/scaling.cpp control/blf_position.cpp control/attitude_extraction.cpp
  control/amfc_attitude.cpp control/mixer.cpp control/chance_radius.cpp control/waypoints.cpp
  control/thrust_set.cpp control/halfspace_projection.cpp control/safety_filter.cpp
  control/state_predictor.cpp control/cascaded_attitude.cpp)
target_link_libraries(blf_control PUBLIC blf_model PRIVATE blf_warnings)

# Closed-loop composition of the library at the distributed system's loop rates.
add_library(blf_estimation estimation/cv_kalman.cpp estimation/force_disturbance_observer.cpp
                           estimation/state_estimator.cpp)
target_link_libraries(blf_estimation PUBLIC blf_model PRIVATE blf_warnings)

# The five stages of the system, the metrics and the reports every run writes.
add_library(blf_sim sim/stages.cpp sim/metrics.cpp sim/setup.cpp sim/step_record.cpp
                    sim/report.cpp sim/estimate_error.cpp)
target_link_libraries(blf_sim PUBLIC blf_control blf_estimation blf_scenario
                                     nlohmann_json::nlohmann_json PRIVATE blf_warnings)

# The topology manifest of idl/blf_msgs.idl as data (node/topology.hpp).
add_library(blf_topology node/topology.cpp)
target_include_directories(blf_topology PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(blf_topology PUBLIC blf_msgs PRIVATE blf_warnings)

# Nodes (common/nodes: the five loops as plain objects on blf::msg) and the in-process executor
# (docs/architecture.md). No DDS and no clocks: the distributed executors live in services/.
add_library(blf_node node/inprocess_executor.cpp node/closed_loop.cpp node/multi_vehicle.cpp
                     nodes/plant_node.cpp
                     nodes/perception_node.cpp nodes/position_node.cpp nodes/attitude_node.cpp
                     nodes/mixer_node.cpp nodes/state_estimator_node.cpp node/flight.cpp
                     node/input_check.cpp)
target_link_libraries(blf_node PUBLIC blf_sim blf_topology blf_fault blf_msgs PRIVATE blf_warnings)

# Scenario files -> typed configuration (reads files; kept apart from the math).
add_library(blf_scenario scenario/scenario.cpp scenario/yaml_reader.cpp scenario/faults_reader.cpp
                         scenario/declared_reader.cpp scenario/params.cpp
                         scenario/params_plant.cpp scenario/params_control.cpp
                         scenario/vehicles.cpp)
target_link_libraries(blf_scenario PUBLIC blf_model blf_control blf_estimation blf_fault
                                   PRIVATE blf_topology yaml-cpp blf_warnings)

# Fault injection on a link (latency, loss, outages, duplication, reordering): pure, seeded.
add_library(blf_fault fault/fault_model.cpp)
target_include_directories(blf_fault PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(blf_fault PRIVATE blf_warnings)

# The middleware seam. Services link blf_bus and see only bus/bus.hpp and blf::msg; each vendor
# lives in its own folder and target, and only those targets see vendor or generated headers.
add_library(blf_bus_fastdds STATIC bus/fastdds/participant.cpp $<TARGET_OBJECTS:blf_msgs_fastdds>)
target_include_directories(blf_bus_fastdds PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_include_directories(blf_bus_fastdds SYSTEM PRIVATE ${BLF_GEN}/fastdds)
target_link_libraries(blf_bus_fastdds PUBLIC blf_msgs PRIVATE fastrtps fastcdr blf_warnings)
add_dependencies(blf_bus_fastdds blf_msgs_fastdds)

add_library(blf_bus_cyclonedds STATIC bus/cyclonedds/participant.cpp bus/cyclonedds/bind_pin.cpp
                                      $<TARGET_OBJECTS:blf_msgs_cyclone>)
target_include_directories(blf_bus_cyclonedds PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_include_directories(blf_bus_cyclonedds SYSTEM PRIVATE ${BLF_GEN}/cyclone)
target_link_libraries(blf_bus_cyclonedds PUBLIC blf_msgs PRIVATE CycloneDDS::ddsc blf_warnings)
# Cyclone's DDS-Security plugins are loaded by full path (docs/security.md): Debian puts them in
# a folder of their own, outside libddsc's RUNPATH.
find_library(BLF_CYCLONE_SECURITY_AUTH dds_security_auth
             PATHS /usr/lib/${CMAKE_LIBRARY_ARCHITECTURE}/libddsc0debian NO_DEFAULT_PATH)
if(NOT BLF_CYCLONE_SECURITY_AUTH)
  message(FATAL_ERROR "Cyclone DDS security plugins not found (Debian package libddsc0debian)")
endif()
get_filename_component(BLF_CYCLONE_SECURITY_DIR ${BLF_CYCLONE_SECURITY_AUTH} DIRECTORY)
target_compile_definitions(blf_bus_cyclonedds
                           PRIVATE BLF_CYCLONE_SECURITY_DIR="${BLF_CYCLONE_SECURITY_DIR}")
add_dependencies(blf_bus_cyclonedds blf_msgs_cyclone)

add_library(blf_bus bus/bus.cpp bus/qos.cpp)
target_include_directories(blf_bus PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(blf_bus PUBLIC blf_msgs PRIVATE blf_bus_fastdds blf_bus_cyclonedds blf_warnings)

# Service runtime: clocks, signals, loop statistics (never linked into the math).
add_library(blf_runtime runtime/signals.cpp runtime/loop_stats.cpp)
target_include_directories(blf_runtime PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(blf_runtime PUBLIC nlohmann_json::nlohmann_json PRIVATE blf_warnings)

# MCAP container (common/mcap): writer, strict reader, recovery. Files only; no DDS, no threads.
find_package(PkgConfig REQUIRED)
pkg_check_modules(ZSTD REQUIRED IMPORTED_TARGET libzstd)
add_library(blf_mcap
  mcap/crc32.cpp mcap/records.cpp mcap/parse.cpp mcap/compression.cpp mcap/file_io.cpp
  mcap/chunk.cpp mcap/mcap_writer.cpp mcap/mcap_reader.cpp mcap/reader_scan.cpp mcap/recover.cpp)
target_include_directories(blf_mcap PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(blf_mcap PRIVATE PkgConfig::ZSTD blf_warnings)
