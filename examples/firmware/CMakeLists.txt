# jetshape example firmware: the robust case-1 slew of Liu & Wie (1992) played
# by the jetshape scheduler, then re-solved on board for a changed plant, on
# the MPS2-AN386 board (Cortex-M4F, under qemu-system-arm) or on the host.
# A project of its own: it finds jetshape as any firmware project does, with
# find_package, and needs nothing else from this repository but the spec
# ../paper_case1_robust.toml. See docs/firmware.md, "The example firmware".
#
#   jetshape_dir="$(.venv/bin/jetshape --cmake-dir)"      # or any installed jetshape
#   # Cortex-M4F:
#   cmake -S examples/firmware -B build/fw -Djetshape_DIR="$jetshape_dir" \
#         -DCMAKE_TOOLCHAIN_FILE="$jetshape_dir/arm-none-eabi.cmake"
#   cmake --build build/fw
#   qemu-system-arm -M mps2-an386 -cpu cortex-m4 -nographic -monitor none \
#       -semihosting-config enable=on,target=native -kernel build/fw/fw.elf
#   # host:
#   cmake -S examples/firmware -B build/fw_host -Djetshape_DIR="$jetshape_dir"
#   cmake --build build/fw_host && build/fw_host/fw
#
# or examples/firmware/run-example, which does both and checks the printed
# edges and re-solved times against the generated manifest.json.
cmake_minimum_required(VERSION 3.20)
project(jetshape_example_firmware LANGUAGES C)

if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE MinSizeRel CACHE STRING "Build type (default MinSizeRel: -Os)" FORCE)
endif()

if(CMAKE_CROSSCOMPILING)
  # The board support: startup code, linker script, semihosting, newlib hooks.
  find_package(jetshape 0.2 CONFIG REQUIRED COMPONENTS mps2_an386)
  set(board fw_board_mps2_an386.c)
else()
  find_package(jetshape 0.2 CONFIG REQUIRED)
  set(board fw_board_host.c)
endif()

add_executable(fw main.c fw_board.h ${board})
# No C_STANDARD: the firmware is compiled in the compiler's default dialect (gnu17
# for gcc 12), as a project that sets none gets, and so are the generated sources.
if(NOT CMAKE_CROSSCOMPILING)
  # A C++17 source that includes every generated header, as a C++ flight
  # framework would (the cross toolchain has no C++ library to link).
  enable_language(CXX)
  target_sources(fw PRIVATE fw_cxx.cpp)
  set_target_properties(fw PROPERTIES CXX_STANDARD 17 CXX_STANDARD_REQUIRED ON)
endif()
# Generates <build>/jetshape/pc1r/{pc1r_table.c,.h, pc1r_config.h, pc1r_resolve*.c/.h,
# manifest.json} at build time, compiles them into fw, links the runtime and libm.
jetshape_add_table(fw SPEC ../paper_case1_robust.toml)
target_link_libraries(fw PRIVATE jetshape::warnings)
# Float builds are also held to -Wdouble-promotion (docs/design.md "C conventions").
target_compile_options(fw PRIVATE -Wdouble-promotion)
target_compile_options(jetshape_runtime PRIVATE -Wdouble-promotion)
if(CMAKE_CROSSCOMPILING)
  target_link_libraries(fw PRIVATE jetshape::mps2_an386)
  set_target_properties(fw PROPERTIES SUFFIX ".elf")
endif()
