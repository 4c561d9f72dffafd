# Build-time code generation from blf_msgs.idl. Nothing generated is committed.
#  - gen/bindings: plain C++ structs (blf::msg) and the vendor conversions (gen_bindings.py)
#  - gen/fastdds:  fastddsgen C++ types (2.9 API; no -typeobject, or Cyclone drops the endpoint)
#  - gen/cyclone:  idlc C types (Debian ships no Cyclone C++ binding)
# Both vendors write a blf_msgs.h, so the folders stay apart and each backend sees only its own.
find_package(Python3 REQUIRED COMPONENTS Interpreter)
find_program(FASTDDSGEN fastddsgen REQUIRED)
find_program(IDLC idlc REQUIRED)

set(BLF_IDL ${CMAKE_CURRENT_SOURCE_DIR}/blf_msgs.idl)

set(BLF_BINDINGS ${BLF_GEN}/bindings/messages.hpp ${BLF_GEN}/bindings/fastdds_convert.hpp
                 ${BLF_GEN}/bindings/cyclone_convert.hpp ${BLF_GEN}/bindings/idl_text.hpp
                 ${BLF_GEN}/bindings/cdr_codec.hpp)
add_custom_command(
  OUTPUT ${BLF_BINDINGS}
  COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/gen_bindings.py ${BLF_IDL}
          ${BLF_GEN}/bindings
  DEPENDS ${BLF_IDL} ${CMAKE_CURRENT_SOURCE_DIR}/gen_bindings.py
  COMMENT "Generating blf::msg bindings from blf_msgs.idl")

set(BLF_FASTDDS_GEN ${BLF_GEN}/fastdds/blf_msgs.cxx ${BLF_GEN}/fastdds/blf_msgsPubSubTypes.cxx
                    ${BLF_GEN}/fastdds/blf_msgs.h ${BLF_GEN}/fastdds/blf_msgsPubSubTypes.h)
add_custom_command(
  OUTPUT ${BLF_FASTDDS_GEN}
  COMMAND ${CMAKE_COMMAND} -E make_directory ${BLF_GEN}/fastdds
  COMMAND ${FASTDDSGEN} -replace -d ${BLF_GEN}/fastdds ${BLF_IDL} > ${BLF_GEN}/fastddsgen.log
  DEPENDS ${BLF_IDL}
  COMMENT "fastddsgen blf_msgs.idl")

set(BLF_CYCLONE_GEN ${BLF_GEN}/cyclone/blf_msgs.c ${BLF_GEN}/cyclone/blf_msgs.h)
add_custom_command(
  OUTPUT ${BLF_CYCLONE_GEN}
  COMMAND ${CMAKE_COMMAND} -E make_directory ${BLF_GEN}/cyclone
  COMMAND ${IDLC} -Wno-implicit-extensibility -o ${BLF_GEN}/cyclone ${BLF_IDL}
  DEPENDS ${BLF_IDL}
  COMMENT "idlc blf_msgs.idl")
# The ROS 2 types of the mirror (docs/ros2.md): Cyclone descriptors only.
set(BLF_ROS2_IDL ${CMAKE_CURRENT_SOURCE_DIR}/ros2_msgs.idl)
set(BLF_CYCLONE_ROS2_GEN ${BLF_GEN}/cyclone/ros2_msgs.c ${BLF_GEN}/cyclone/ros2_msgs.h)
add_custom_command(
  OUTPUT ${BLF_CYCLONE_ROS2_GEN}
  COMMAND ${CMAKE_COMMAND} -E make_directory ${BLF_GEN}/cyclone
  COMMAND ${IDLC} -Wno-implicit-extensibility -o ${BLF_GEN}/cyclone ${BLF_ROS2_IDL}
  DEPENDS ${BLF_ROS2_IDL}
  COMMENT "idlc ros2_msgs.idl")

add_custom_target(blf_msgs_gen DEPENDS ${BLF_BINDINGS})
# The plain message structs: what services include.
add_library(blf_msgs INTERFACE)
target_include_directories(blf_msgs INTERFACE ${BLF_GEN}/bindings ${CMAKE_CURRENT_SOURCE_DIR})
add_dependencies(blf_msgs blf_msgs_gen)

# Vendor type support, compiled without the project's warning flags (generated code).
add_library(blf_msgs_fastdds OBJECT ${BLF_GEN}/fastdds/blf_msgs.cxx
                                    ${BLF_GEN}/fastdds/blf_msgsPubSubTypes.cxx)
target_include_directories(blf_msgs_fastdds PUBLIC ${BLF_GEN}/fastdds)
target_link_libraries(blf_msgs_fastdds PUBLIC fastrtps fastcdr)
set_target_properties(blf_msgs_fastdds PROPERTIES POSITION_INDEPENDENT_CODE ON)

add_library(blf_msgs_cyclone OBJECT ${BLF_GEN}/cyclone/blf_msgs.c ${BLF_GEN}/cyclone/ros2_msgs.c)
target_include_directories(blf_msgs_cyclone PUBLIC ${BLF_GEN}/cyclone)
target_link_libraries(blf_msgs_cyclone PUBLIC CycloneDDS::ddsc)
