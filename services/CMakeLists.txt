# What every executable shares: outputs; and for the DDS services, the service skeleton.
add_library(blf_outputs common/outputs.cpp)
target_include_directories(blf_outputs PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(blf_outputs PUBLIC blf_node nlohmann_json::nlohmann_json PRIVATE blf_warnings)

add_library(blf_service common/service.cpp common/executor.cpp common/lockstep_executor.cpp
                        common/realtime_executor.cpp)
target_include_directories(blf_service PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(blf_service PUBLIC blf_bus blf_runtime blf_outputs blf_node spdlog::spdlog
                                         CLI11::CLI11 PRIVATE blf_warnings)

add_executable(blf_inprocess inprocess_runner/main.cpp)
target_link_libraries(blf_inprocess PRIVATE blf_outputs CLI11::CLI11 spdlog::spdlog blf_warnings)

# One vehicle's five nodes in one process, DDS only between the vehicles (docs/multi_vehicle.md).
add_executable(blf_vehicle vehicle/main.cpp)
target_link_libraries(blf_vehicle PRIVATE blf_outputs blf_bus blf_runtime CLI11::CLI11
                                          spdlog::spdlog blf_warnings)

# One executable per flight node of the manifest ("// @node NAME ID clock|node" in
# idl/blf_msgs.idl), each from services/NAME/main.cpp.
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/idl/blf_msgs.idl)
file(STRINGS ${PROJECT_SOURCE_DIR}/idl/blf_msgs.idl blf_node_lines
     REGEX "^// @node [a-z_0-9]+ [0-9]+ (clock|node)( when=[a-z_.]+)?$")
foreach(line ${blf_node_lines})
  string(REGEX REPLACE "^// @node ([a-z_0-9]+) .*" "\\1" svc "${line}")
  add_executable(${svc} ${svc}/main.cpp)
  target_link_libraries(${svc} PRIVATE blf_service blf_warnings)
endforeach()

add_executable(recorder recorder/main.cpp)
target_link_libraries(recorder PRIVATE blf_service blf_mcap blf_warnings)

# blf_rec's info, export and recover as functions (no DDS): the tool, its unit tests and its
# fuzzer (tests/fuzz) use them.
# ROS 2 messages from the flight's (docs/ros2.md): definitions, type hashes, CDR encoders. Pure.
add_library(blf_ros2 common/ros2_types.cpp)
target_include_directories(blf_ros2 PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(blf_ros2 PUBLIC blf_msgs PRIVATE blf_model blf_warnings)

add_library(blf_rec_commands blf_rec/commands.cpp blf_rec/ros2_export.cpp)
target_include_directories(blf_rec_commands PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(blf_rec_commands PUBLIC blf_mcap blf_msgs PRIVATE blf_scenario blf_ros2
                                                                      blf_warnings)

add_executable(blf_rec blf_rec/main.cpp)
target_link_libraries(blf_rec PRIVATE blf_rec_commands blf_service blf_mcap CLI11::CLI11
                                      blf_warnings)

# Follows ServiceStatus and prints it as JSON lines: what the launcher reads for readiness,
# progress and failure.
add_executable(blf_status blf_status/main.cpp)
target_link_libraries(blf_status PRIVATE blf_bus blf_topology blf_runtime blf_sim CLI11::CLI11
                                         nlohmann_json::nlohmann_json blf_warnings)

# A hostile writer of bad samples on one topic, for the tests of validated inputs.
add_executable(blf_rogue blf_rogue/main.cpp)
target_link_libraries(blf_rogue PRIVATE blf_bus blf_runtime CLI11::CLI11 blf_warnings)

# The declared parameters' tables for docs/scenario_schema.md (common/scenario/params.hpp).
add_executable(blf_params blf_params/main.cpp)
target_link_libraries(blf_params PRIVATE blf_scenario CLI11::CLI11 blf_warnings)

# The live bridge (docs/bridge.md): a Foxglove WebSocket server and the live page. websocketpp
# 0.8 does not compile as C++20, so its server is a C++17 library behind a header that names none
# of it. The page is one HTML file, compiled in.
find_path(WEBSOCKETPP_INCLUDE_DIR websocketpp/server.hpp REQUIRED)
find_package(Boost 1.74 REQUIRED)
find_package(Threads REQUIRED)
add_library(blf_foxglove_server bridge/foxglove_server.cpp)
set_target_properties(blf_foxglove_server PROPERTIES CXX_STANDARD 17)
target_include_directories(blf_foxglove_server SYSTEM PRIVATE ${WEBSOCKETPP_INCLUDE_DIR}
                                                              ${Boost_INCLUDE_DIRS})
target_link_libraries(blf_foxglove_server PRIVATE nlohmann_json::nlohmann_json Threads::Threads
                                                  blf_warnings)
set(blf_bridge_page ${CMAKE_CURRENT_SOURCE_DIR}/bridge/web/index.html)
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${blf_bridge_page})
file(READ ${blf_bridge_page} BLF_BRIDGE_INDEX_HTML)
configure_file(bridge/bridge_page.cpp.in ${CMAKE_CURRENT_BINARY_DIR}/bridge_page.cpp @ONLY)
add_library(blf_bridge_scene bridge/scene.cpp)  # pure: samples in, JSON out
target_include_directories(blf_bridge_scene PUBLIC bridge)
target_link_libraries(blf_bridge_scene PUBLIC blf_msgs blf_scenario nlohmann_json::nlohmann_json
                                       PRIVATE blf_warnings)
add_executable(blf_bridge bridge/main.cpp ${CMAKE_CURRENT_BINARY_DIR}/bridge_page.cpp)
target_link_libraries(blf_bridge PRIVATE blf_service blf_bridge_scene blf_foxglove_server
                                         blf_warnings)

# The ROS 2 mirror (docs/ros2.md): the flight on rt/ topics in standard ROS 2 types.
add_executable(ros2_mirror ros2_mirror/main.cpp)
target_link_libraries(ros2_mirror PRIVATE blf_service blf_ros2 blf_warnings)
# What a ROS 2 node sees of the mirror: its tests' probe.
add_executable(blf_ros2_probe blf_ros2_probe/main.cpp)
target_link_libraries(blf_ros2_probe PRIVATE blf_bus blf_runtime blf_ros2 CLI11::CLI11
                                             nlohmann_json::nlohmann_json blf_warnings)
