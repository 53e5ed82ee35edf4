# jetshape example firmware: the robust case-1 slew of Liu & Wie (1992) played
# by the jetshape scheduler from SysTick on the MPS2-AN386 board (Cortex-M4F),
# run under qemu-system-arm. See docs/firmware.md, "The example firmware".
#
#   cmake -S examples/firmware -B build/example_firmware \
#         -DCMAKE_TOOLCHAIN_FILE=$PWD/firmware/cmake/arm-none-eabi.cmake \
#         -DJETSHAPE_PYTHON=$PWD/.venv/bin/python
#   cmake --build build/example_firmware
#   qemu-system-arm -M mps2-an386 -cpu cortex-m4 -nographic -monitor none \
#       -semihosting-config enable=on,target=native \
#       -kernel build/example_firmware/fw.elf
#
# or examples/firmware/run-example, which also checks the printed edges
# against the generated manifest.json.
cmake_minimum_required(VERSION 3.20)
project(jetshape_example_firmware LANGUAGES C)

if(NOT CMAKE_CROSSCOMPILING)
  message(FATAL_ERROR "examples/firmware is a cross build: configure it with "
    "-DCMAKE_TOOLCHAIN_FILE=<jetshape>/firmware/cmake/arm-none-eabi.cmake")
endif()
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE MinSizeRel CACHE STRING "Build type (default MinSizeRel: -Os)" FORCE)
endif()

get_filename_component(_jet_root "${CMAKE_CURRENT_SOURCE_DIR}/../.." ABSOLUTE)

# The build-step function (finds the Python that runs the generator:
# -DJETSHAPE_PYTHON=..., default <jetshape>/.venv/bin/python).
include("${_jet_root}/firmware/cmake/jetshape.cmake")

# The runtime (jetshape_runtime, jetshape_warnings) and the board support
# (startup code, linker script, semihosting, newlib hooks).
add_subdirectory("${_jet_root}/firmware" "${CMAKE_CURRENT_BINARY_DIR}/jetshape_runtime")
add_subdirectory("${_jet_root}/firmware/target" "${CMAKE_CURRENT_BINARY_DIR}/jetshape_target")
# Float builds are also held to -Wdouble-promotion (DESIGN.md "C conventions").
target_compile_options(jetshape_runtime PRIVATE -Wdouble-promotion)

add_executable(fw main.c fw_board.h)
set_target_properties(fw PROPERTIES C_STANDARD 99 C_STANDARD_REQUIRED ON C_EXTENSIONS OFF
  SUFFIX ".elf")
# Generates <build>/jetshape/pc1r/{pc1r_table.c,pc1r_table.h,pc1r_config.h,manifest.json}
# at build time, compiles the table into fw, links jetshape_runtime.
jetshape_add_table(fw SPEC ../paper_case1_robust.toml)
# examples/example_store.h: the table through the store, shared with the demo.
target_include_directories(fw PRIVATE "${CMAKE_CURRENT_SOURCE_DIR}/..")
target_link_libraries(fw PRIVATE jetshape_target_mps2_an386 jetshape_warnings)
target_compile_options(fw PRIVATE -Wdouble-promotion)
