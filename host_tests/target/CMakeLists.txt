# jetshape on-target tests: the host Unity tests (host_tests/test_*.c),
# unchanged, cross-compiled for the Cortex-M4F and run under QEMU's model of
# the MPS2-AN386 board, with Unity's output and the exit status carried by
# semihosting (docs/design.md "Tests, in layers", 3).
#
#   cmake -S host_tests/target -B build/target_tests \
#         -DCMAKE_TOOLCHAIN_FILE=firmware/cmake/arm-none-eabi.cmake
#   cmake --build build/target_tests
#   ctest --test-dir build/target_tests -L target --output-on-failure
#
# or simply host_tests/run-target-tests. See docs/firmware.md.
#
# Unity: -DUNITY_SOURCE_DIR=/path/to/Unity (compiled here for the target), else
# jetshape's compatible harness in ../unity_compat. An installed Unity is a
# host library and is not looked for.
cmake_minimum_required(VERSION 3.20)
project(jetshape_target_tests LANGUAGES C)

# Test the code as it would fly: -Os, like bench/size (override as usual).
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE MinSizeRel CACHE STRING "Build type (default MinSizeRel: -Os)" FORCE)
endif()

if(NOT CMAKE_CROSSCOMPILING)
  message(FATAL_ERROR "host_tests/target is a cross build: configure it with "
    "-DCMAKE_TOOLCHAIN_FILE=<jetshape>/firmware/cmake/arm-none-eabi.cmake")
endif()

set(UNITY_SOURCE_DIR "" CACHE PATH
  "A Unity source tree (the folder that holds src/unity.c)")
set(JETSHAPE_PYTHON "" CACHE FILEPATH
  "Python interpreter for the table-image test vectors (python -m jetshape_testing.vectors)")
set(JETSHAPE_TARGET_TEST_TIMEOUT 120 CACHE STRING "CTest timeout of each on-target test, seconds")

set(_jet_host_tests "${CMAKE_CURRENT_SOURCE_DIR}/..")
set(_jet_root "${_jet_host_tests}/..")

# QEMU runs each test: ctest prepends this to the test executable's path.
#   -M mps2-an386 -cpu cortex-m4   the board (AN386 = Cortex-M4 with FPU)
#   -nographic                     no display; serial/monitor on stdio
#   -monitor none                  ... but no monitor: stdin is not read
#   -semihosting-config enable=on,target=native
#                                  semihosting calls served by QEMU itself
#                                  (not a gdb); their console output
#                                  goes to QEMU's stderr
#   -kernel <elf>                  load the ELF; the core boots from its
#                                  vector table at 0x0
find_program(JETSHAPE_QEMU_SYSTEM_ARM qemu-system-arm)
if(NOT JETSHAPE_QEMU_SYSTEM_ARM)
  message(FATAL_ERROR "qemu-system-arm not found (apt-get install qemu-system-arm)")
endif()
if(NOT CMAKE_CROSSCOMPILING_EMULATOR)
  set(CMAKE_CROSSCOMPILING_EMULATOR
    "${JETSHAPE_QEMU_SYSTEM_ARM};-M;mps2-an386;-cpu;cortex-m4;-nographic;-monitor;none;-semihosting-config;enable=on,target=native;-kernel")
endif()

enable_testing()

add_subdirectory("${_jet_root}/firmware" "${CMAKE_CURRENT_BINARY_DIR}/firmware")
add_subdirectory("${_jet_root}/firmware/target" "${CMAKE_CURRENT_BINARY_DIR}/firmware_target")
# Float builds are also held to -Wdouble-promotion (docs/design.md "C conventions").
target_compile_options(jetshape_runtime PRIVATE -Wdouble-promotion)

# ---------------------------------------------------------------------------
# Unity (same choices as host_tests/CMakeLists.txt, minus the host-only ones)
# ---------------------------------------------------------------------------
include("${_jet_host_tests}/cmake/jet_unity.cmake")
if(UNITY_SOURCE_DIR)
  jet_unity_from_user_source("${UNITY_SOURCE_DIR}")
else()
  jet_unity_harness()
  # Float builds are held to -Wdouble-promotion (docs/design.md "C conventions").
  target_compile_options(jetshape_unity_impl PRIVATE -Wdouble-promotion)
endif()
message(STATUS "jetshape: Unity (target) = ${JETSHAPE_UNITY_CHOSEN}")

# ---------------------------------------------------------------------------
# jet_add_target_test(NAME <name> SOURCES <src>... [LABELS <label>...]
#                     [INCLUDE_DIRS <dir>...])
#
# One Unity test program for the board, registered with CTest under the label
# `target` (ctest runs it through CMAKE_CROSSCOMPILING_EMULATOR). main()'s
# return value (UNITY_END(): the failure count) becomes QEMU's exit status,
# so a failing test fails CTest. A fault ends QEMU with 128 + exception.
# ---------------------------------------------------------------------------
function(jet_add_target_test)
  cmake_parse_arguments(PARSE_ARGV 0 T "" "NAME" "SOURCES;LABELS;INCLUDE_DIRS")
  if(NOT T_NAME OR NOT T_SOURCES)
    message(FATAL_ERROR "jet_add_target_test: NAME and SOURCES are required")
  endif()
  add_executable(${T_NAME} ${T_SOURCES})
  set_target_properties(${T_NAME} PROPERTIES
    C_STANDARD 99 C_EXTENSIONS OFF SUFFIX ".elf")
  target_include_directories(${T_NAME} PRIVATE ${T_INCLUDE_DIRS})
  target_compile_options(${T_NAME} PRIVATE -Wdouble-promotion)
  target_link_libraries(${T_NAME} PRIVATE
    jetshape_runtime jetshape_unity_impl jetshape_warnings jetshape_target_mps2_an386 m)
  add_test(NAME ${T_NAME} COMMAND ${T_NAME})
  set_tests_properties(${T_NAME} PROPERTIES
    LABELS "target;unity;${T_LABELS}"
    TIMEOUT ${JETSHAPE_TARGET_TEST_TIMEOUT}
    # The exit status decides (no PASS_REGULAR_EXPRESSION: CTest would then
    # ignore it); Unity's summary naming failures fails the test as well.
    FAIL_REGULAR_EXPRESSION "[0-9]+ Tests [1-9][0-9]* Failures")
endfunction()

# ---------------------------------------------------------------------------
# Tests: the host test sources, unchanged.
#   test_scheduler.c  - runtime only
#   test_solver_core.c - the re-solver's LU and Newton, in float
#   test_onboard.c    - the re-solver's driver on a hand-made model, float and double
#   test_table_load.c - runtime only: the encode -> stage -> activate helper
#   test_table.c      - runtime + the table-image vectors, which Python writes
#                       at build time as a C header and the test compiles in:
#                       no file I/O on the target
#   test_store_faults.c - the same vectors, jet_table_store.c compiled in with its
#                       fault hook: power loss at every write of the store
#   test_store_sequences.c - random store/scheduler call sequences with
#                       upsets and power cuts (fuzz/store_sequence.c)
#   test_auth.c       - host only: needs mbed TLS, which a firmware builds and
#                       links itself (the target here has none)
#   test_table_tool.c - a host command-line tool (files, argv), not a Unity
#                       test: not built here
# ---------------------------------------------------------------------------
jet_add_target_test(NAME target_test_scheduler
  SOURCES "${_jet_host_tests}/test_scheduler.c"
  LABELS scheduler)
jet_add_target_test(NAME target_test_table_load
  SOURCES "${_jet_host_tests}/test_table_load.c"
  LABELS table)
# The re-solver's solver core in float, the Cortex-M4F's precision.
jet_add_target_test(NAME target_test_solver_core_float
  SOURCES "${_jet_host_tests}/test_solver_core.c"
  LABELS resolve)
target_compile_definitions(target_test_solver_core_float PRIVATE JET_REAL_FLOAT=1)
# The re-solver's driver on a hand-made model, in float and in double (soft double on the M4F).
jet_add_target_test(NAME target_test_onboard_float
  SOURCES "${_jet_host_tests}/test_onboard.c"
  LABELS resolve)
target_compile_definitions(target_test_onboard_float PRIVATE JET_REAL_FLOAT=1)
jet_add_target_test(NAME target_test_onboard_double
  SOURCES "${_jet_host_tests}/test_onboard.c"
  LABELS resolve)

if(JETSHAPE_PYTHON)
  set(_jet_vec_python "${JETSHAPE_PYTHON}")
else()
  find_package(Python3 3.11 COMPONENTS Interpreter)
  set(_jet_vec_python "${Python3_EXECUTABLE}")
endif()
if(_jet_vec_python)
  set(_jet_vec_dir "${CMAKE_CURRENT_BINARY_DIR}/table_vectors")
  set(_jet_generator "${_jet_root}/generator")
  set(_jet_testing "${_jet_root}/testing") # the test-only helpers, not in the wheel
  add_custom_command(
    OUTPUT "${_jet_vec_dir}/jet_table_vectors.h"
    COMMAND "${CMAKE_COMMAND}" -E env "PYTHONPATH=${_jet_generator}:${_jet_testing}"
            "${_jet_vec_python}" -m jetshape_testing.vectors "${_jet_vec_dir}"
    DEPENDS "${_jet_generator}/jetshape/image/table.py" "${_jet_testing}/jetshape_testing/vectors.py"
            "${_jet_generator}/jetshape/model/constants.py" "${_jet_generator}/jetshape/schedule/pulses.py"
    COMMENT "jetshape: writing table-image test vectors"
    VERBATIM)
  jet_add_target_test(NAME target_test_table
    SOURCES "${_jet_host_tests}/test_table.c" "${_jet_vec_dir}/jet_table_vectors.h"
    INCLUDE_DIRS "${_jet_vec_dir}"
    LABELS table)
  jet_add_target_test(NAME target_test_store_faults
    SOURCES "${_jet_host_tests}/test_store_faults.c" "${_jet_root}/firmware/jet_table_store.c"
            "${_jet_vec_dir}/jet_table_vectors.h"
    INCLUDE_DIRS "${_jet_vec_dir}"
    LABELS table)
  target_compile_definitions(target_test_store_faults PRIVATE JET_TABLE_FAULT_INJECTION)
  jet_add_target_test(NAME target_test_store_sequences
    SOURCES "${_jet_host_tests}/test_store_sequences.c" "${_jet_root}/fuzz/store_sequence.c"
            "${_jet_root}/firmware/jet_table_store.c" "${_jet_vec_dir}/jet_table_vectors.h"
    INCLUDE_DIRS "${_jet_vec_dir}" "${_jet_root}/fuzz"
    LABELS table scheduler)
  target_compile_definitions(target_test_store_sequences PRIVATE JET_TABLE_FAULT_INJECTION)
else()
  message(WARNING "jetshape: no Python 3.11 for the table-image vectors; "
                  "target_test_table is not built (give -DJETSHAPE_PYTHON=...)")
endif()

# The generated-table tests (host_tests/generated/, which runs
# `jetshape generate` on every example spec) and the re-solver tests
# (host_tests/resolve/, float): the same CMakeLists.txt files, with
# jet_add_unity_test meaning "for the target" here.
option(JETSHAPE_TARGET_GENERATED_TESTS
  "Also run host_tests/generated on the target (needs JETSHAPE_PYTHON with jetshape)" ON)
if(JETSHAPE_TARGET_GENERATED_TESTS AND EXISTS "${_jet_host_tests}/generated/CMakeLists.txt")
  function(jet_add_unity_test)
    cmake_parse_arguments(PARSE_ARGV 0 T "" "NAME" "SOURCES;LABELS;LIBRARIES;INCLUDE_DIRS")
    jet_add_target_test(NAME target_${T_NAME} SOURCES ${T_SOURCES}
      LABELS ${T_LABELS} INCLUDE_DIRS ${T_INCLUDE_DIRS})
    if(T_LIBRARIES)
      target_link_libraries(target_${T_NAME} PRIVATE ${T_LIBRARIES})
    endif()
  endfunction()
  add_subdirectory("${_jet_host_tests}/generated" "${CMAKE_CURRENT_BINARY_DIR}/generated")
  # The re-solver tests (host_tests/resolve/) in float, the precision of the board's FPU.
  set(JETSHAPE_RESOLVE_REALS float)
  add_subdirectory("${_jet_host_tests}/resolve" "${CMAKE_CURRENT_BINARY_DIR}/resolve")
endif()
