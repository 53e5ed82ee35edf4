# jetshape host tests: the firmware runtime compiled for the workstation and
# checked with Unity through CTest.
#
#   cmake -S host_tests -B build/host_tests
#   cmake --build build/host_tests
#   ctest --test-dir build/host_tests --output-on-failure
#
# Unity is resolved in the order of docs/design.md "Unity" (first hit wins):
#   1. an installed Unity:   find_package(unity CONFIG)  (skip it with
#                            -DCMAKE_DISABLE_FIND_PACKAGE_unity=ON)
#   2. a Unity source tree:  -DUNITY_SOURCE_DIR=/path/to/Unity
#   3. the pinned release:   -DJETSHAPE_UNITY_DOWNLOAD=ON (SHA-256 checked)
#   4. our compatible harness in unity_compat/ (see its README.md)
# The configure step prints which one was chosen.
cmake_minimum_required(VERSION 3.20)
project(jetshape_host_tests LANGUAGES C)

set(UNITY_SOURCE_DIR "" CACHE PATH
  "A Unity source tree (the folder that holds src/unity.c)")
option(JETSHAPE_UNITY_DOWNLOAD
  "Download the pinned Unity release if no installed or given Unity is found" OFF)
# The pinned release. The hash is that of GitHub's tag archive; it equals
# `git archive --format=tar --prefix=Unity-2.6.0/ v2.6.0 | gzip -n | sha256sum`
# on the upstream repository, so it can be re-derived without trusting a download.
set(JETSHAPE_UNITY_VERSION "2.6.0")
set(JETSHAPE_UNITY_SHA256 "aa4c9fb1ae5fc5242f914c65f3557e817e40cb37f04a31e5ff76d1ab89dbf674")
set(JETSHAPE_UNITY_URL
  "https://github.com/ThrowTheSwitch/Unity/archive/refs/tags/v${JETSHAPE_UNITY_VERSION}.tar.gz"
  CACHE STRING "Where the pinned Unity release is downloaded from (a mirror may be given)")
# The Python that runs the generator (generated/, resolve/) and writes the
# test vectors; host_tests/run-host-tests passes the checkout's .venv.
set(JETSHAPE_PYTHON "" CACHE FILEPATH "Python interpreter with jetshape installed")

enable_testing()

add_subdirectory("${CMAKE_CURRENT_SOURCE_DIR}/../firmware"
                 "${CMAKE_CURRENT_BINARY_DIR}/firmware")

# ---------------------------------------------------------------------------
# Unity resolution. Each step either defines the target jetshape_unity_impl
# and sets JETSHAPE_UNITY_CHOSEN, or leaves both unset for the next step.
# ---------------------------------------------------------------------------

include("${CMAKE_CURRENT_SOURCE_DIR}/cmake/jet_unity.cmake")

# An installed Unity is only usable if it was built with double support;
# otherwise the double assertions would fail to link, so look further.
function(_jet_installed_unity_has_double out)
  include(CheckCSourceCompiles)
  set(CMAKE_REQUIRED_LIBRARIES unity::framework)
  set(CMAKE_REQUIRED_DEFINITIONS -DUNITY_INCLUDE_DOUBLE)
  set(CMAKE_REQUIRED_QUIET ON)
  check_c_source_compiles([[
#include "unity.h"
void setUp(void) {}
void tearDown(void) {}
static void probe(void) { TEST_ASSERT_DOUBLE_WITHIN(1.0, 0.0, 0.0); }
int main(void) { UNITY_BEGIN(); RUN_TEST(probe); return UNITY_END(); }
]] JETSHAPE_INSTALLED_UNITY_HAS_DOUBLE)
  set(${out} ${JETSHAPE_INSTALLED_UNITY_HAS_DOUBLE} PARENT_SCOPE)
endfunction()

# 1. installed
find_package(unity CONFIG QUIET)
if(unity_FOUND AND TARGET unity::framework)
  _jet_installed_unity_has_double(_jet_double_ok)
  if(_jet_double_ok)
    add_library(jetshape_unity_impl INTERFACE)
    target_link_libraries(jetshape_unity_impl INTERFACE unity::framework)
    target_compile_definitions(jetshape_unity_impl INTERFACE ${JETSHAPE_UNITY_DEFINITIONS})
    set(JETSHAPE_UNITY_CHOSEN "installed Unity ${unity_VERSION} (${unity_DIR})")
  else()
    message(STATUS "jetshape: installed Unity at ${unity_DIR} lacks UNITY_INCLUDE_DOUBLE support; not used")
  endif()
endif()

# 2. a given source tree: the user asked for it, so a wrong path is an error.
if(NOT JETSHAPE_UNITY_CHOSEN AND UNITY_SOURCE_DIR)
  jet_unity_from_user_source("${UNITY_SOURCE_DIR}")
endif()

# 3. the pinned release. file(DOWNLOAD) with STATUS and our own hash check
# (rather than FetchContent, whose failures are fatal) so that no network or
# a wrong archive falls through to the harness with a warning.
if(NOT JETSHAPE_UNITY_CHOSEN AND JETSHAPE_UNITY_DOWNLOAD)
  set(_jet_dl_dir "${CMAKE_CURRENT_BINARY_DIR}/_unity")
  set(_jet_tarball "${_jet_dl_dir}/Unity-${JETSHAPE_UNITY_VERSION}.tar.gz")
  set(_jet_src "${_jet_dl_dir}/Unity-${JETSHAPE_UNITY_VERSION}")
  set(_jet_ok FALSE)
  if(EXISTS "${_jet_src}/src/unity.c")
    set(_jet_ok TRUE)
  else()
    message(STATUS "jetshape: downloading Unity ${JETSHAPE_UNITY_VERSION} from ${JETSHAPE_UNITY_URL}")
    file(DOWNLOAD "${JETSHAPE_UNITY_URL}" "${_jet_tarball}"
         STATUS _jet_dl_status TIMEOUT 60 INACTIVITY_TIMEOUT 15)
    list(GET _jet_dl_status 0 _jet_dl_code)
    if(NOT _jet_dl_code EQUAL 0)
      list(GET _jet_dl_status 1 _jet_dl_msg)
      message(WARNING "jetshape: Unity download failed (${_jet_dl_msg}); falling back")
    else()
      file(SHA256 "${_jet_tarball}" _jet_hash)
      if(NOT _jet_hash STREQUAL JETSHAPE_UNITY_SHA256)
        message(WARNING "jetshape: Unity archive SHA-256 is ${_jet_hash}, "
                        "expected ${JETSHAPE_UNITY_SHA256}; not used, falling back")
      else()
        file(ARCHIVE_EXTRACT INPUT "${_jet_tarball}" DESTINATION "${_jet_dl_dir}")
        if(EXISTS "${_jet_src}/src/unity.c")
          set(_jet_ok TRUE)
        else()
          message(WARNING "jetshape: Unity archive has no Unity-${JETSHAPE_UNITY_VERSION}/src/unity.c; falling back")
        endif()
      endif()
    endif()
    if(NOT _jet_ok)
      file(REMOVE "${_jet_tarball}")
    endif()
  endif()
  if(_jet_ok)
    jet_unity_from_source("${_jet_src}")
    set(JETSHAPE_UNITY_CHOSEN "Unity ${JETSHAPE_UNITY_VERSION} downloaded, SHA-256 checked (${_jet_src})")
  endif()
endif()

# 4. our harness.
if(NOT JETSHAPE_UNITY_CHOSEN)
  jet_unity_harness()
  if(UNIX)
    target_link_libraries(jetshape_unity_impl PRIVATE m)
  endif()
endif()

message(STATUS "jetshape: Unity = ${JETSHAPE_UNITY_CHOSEN}")

# ---------------------------------------------------------------------------
# jet_add_unity_test(NAME <name> SOURCES <src>... [LABELS <label>...]
#                    [LIBRARIES <target>...] [INCLUDE_DIRS <dir>...])
#
# One Unity test executable, linked with the chosen Unity and the runtime,
# compiled with the project's warning flags and registered with CTest.
# Unity's UNITY_END() returns the failure count, so a failing test exits
# non-zero and CTest reports it.
# ---------------------------------------------------------------------------
function(jet_add_unity_test)
  cmake_parse_arguments(PARSE_ARGV 0 T "" "NAME" "SOURCES;LABELS;LIBRARIES;INCLUDE_DIRS")
  if(NOT T_NAME OR NOT T_SOURCES)
    message(FATAL_ERROR "jet_add_unity_test: NAME and SOURCES are required")
  endif()
  add_executable(${T_NAME} ${T_SOURCES})
  set_target_properties(${T_NAME} PROPERTIES C_STANDARD 99 C_EXTENSIONS OFF)
  target_include_directories(${T_NAME} PRIVATE ${T_INCLUDE_DIRS})
  target_link_libraries(${T_NAME} PRIVATE
    ${T_LIBRARIES} jetshape_runtime jetshape_unity_impl jetshape_warnings)
  if(UNIX)
    # libm for tests that simulate the plant; harmless for the others.
    target_link_libraries(${T_NAME} PRIVATE m)
  endif()
  add_test(NAME ${T_NAME} COMMAND ${T_NAME})
  set_tests_properties(${T_NAME} PROPERTIES LABELS "unity;${T_LABELS}" TIMEOUT 120)
endfunction()

# ---------------------------------------------------------------------------
# Tests
# ---------------------------------------------------------------------------
jet_add_unity_test(NAME test_scheduler
  SOURCES test_scheduler.c
  LABELS scheduler)

# The re-solver's solver core (jet_lu, jet_newton) and its driver (jet_onboard,
# on a hand-made model), each in both precisions.
foreach(_test solver_core onboard)
  jet_add_unity_test(NAME test_${_test}_double
    SOURCES test_${_test}.c
    LABELS resolve)
  jet_add_unity_test(NAME test_${_test}_float
    SOURCES test_${_test}.c
    LABELS resolve)
  target_compile_definitions(test_${_test}_float PRIVATE JET_REAL_FLOAT=1)
  target_compile_options(test_${_test}_float PRIVATE -Wdouble-promotion)
endforeach()

# The encode -> stage -> activate helper and the image-size macros.
jet_add_unity_test(NAME test_table_load
  SOURCES test_table_load.c
  LABELS table)

# The shared table-image vectors are written by the Python encoder at build
# time (python -m jetshape_testing.vectors) and compiled into the test as C data, so
# the C validator is checked on images made by Python (docs/table-format.md).
if(JETSHAPE_PYTHON)
  set(_jet_vec_python "${JETSHAPE_PYTHON}")
else()
  find_package(Python3 3.11 COMPONENTS Interpreter REQUIRED)
  set(_jet_vec_python "${Python3_EXECUTABLE}")
endif()
set(JETSHAPE_TABLE_VECTORS_DIR "${CMAKE_CURRENT_BINARY_DIR}/table_vectors")
set(_jet_generator "${CMAKE_CURRENT_SOURCE_DIR}/../generator")
set(_jet_testing "${CMAKE_CURRENT_SOURCE_DIR}/../testing") # the test-only helpers, not in the wheel
add_custom_command(
  OUTPUT "${JETSHAPE_TABLE_VECTORS_DIR}/jet_table_vectors.h"
  COMMAND "${CMAKE_COMMAND}" -E env "PYTHONPATH=${_jet_generator}:${_jet_testing}"
          "${_jet_vec_python}" -m jetshape_testing.vectors "${JETSHAPE_TABLE_VECTORS_DIR}"
  DEPENDS "${_jet_generator}/jetshape/image/table.py" "${_jet_testing}/jetshape_testing/vectors.py"
          "${_jet_generator}/jetshape/model/constants.py" "${_jet_generator}/jetshape/schedule/pulses.py"
  COMMENT "jetshape: writing table-image test vectors"
  VERBATIM)
jet_add_unity_test(NAME test_table
  SOURCES test_table.c "${JETSHAPE_TABLE_VECTORS_DIR}/jet_table_vectors.h"
  INCLUDE_DIRS "${JETSHAPE_TABLE_VECTORS_DIR}"
  LABELS table)
# Power loss at every write of the store: jet_table_store.c compiled in with its
# fault hook (it then defines every symbol of the store, so the runtime's own
# jet_table_store.o is not linked; the codec comes from the runtime).
jet_add_unity_test(NAME test_store_faults
  SOURCES test_store_faults.c "${CMAKE_CURRENT_SOURCE_DIR}/../firmware/jet_table_store.c"
          "${JETSHAPE_TABLE_VECTORS_DIR}/jet_table_vectors.h"
  INCLUDE_DIRS "${JETSHAPE_TABLE_VECTORS_DIR}"
  LABELS table)
target_compile_definitions(test_store_faults PRIVATE JET_TABLE_FAULT_INJECTION)
# Random sequences of store and scheduler calls, upsets and power cuts: no
# table that failed validation is played (the driver fuzz/fuzz_store.c runs).
jet_add_unity_test(NAME test_store_sequences
  SOURCES test_store_sequences.c "${CMAKE_CURRENT_SOURCE_DIR}/../fuzz/store_sequence.c"
          "${CMAKE_CURRENT_SOURCE_DIR}/../firmware/jet_table_store.c"
          "${JETSHAPE_TABLE_VECTORS_DIR}/jet_table_vectors.h"
  INCLUDE_DIRS "${JETSHAPE_TABLE_VECTORS_DIR}" "${CMAKE_CURRENT_SOURCE_DIR}/../fuzz"
  LABELS table scheduler)
target_compile_definitions(test_store_sequences PRIVATE JET_TABLE_FAULT_INJECTION)
# Authenticated images through the mbed TLS adapter (libmbedtls-dev).
if(TARGET jetshape_auth_mbedtls)
  jet_add_unity_test(NAME test_auth
    SOURCES test_auth.c "${JETSHAPE_TABLE_VECTORS_DIR}/jet_table_vectors.h"
    INCLUDE_DIRS "${JETSHAPE_TABLE_VECTORS_DIR}"
    LIBRARIES jetshape_auth_mbedtls
    LABELS table auth)
else()
  message(WARNING "jetshape: mbed TLS not found (apt-get install libmbedtls-dev): "
                  "test_auth is not built, and authenticated tables are not tested")
endif()
# The command-line driver generator/tests/test_table.py uses (it compiles its
# own copy); built here too so it is held to the project's warning flags.
add_executable(test_table_tool test_table_tool.c "${JETSHAPE_TABLE_VECTORS_DIR}/jet_table_vectors.h")
set_target_properties(test_table_tool PROPERTIES C_STANDARD 99 C_EXTENSIONS OFF)
target_include_directories(test_table_tool PRIVATE "${JETSHAPE_TABLE_VECTORS_DIR}")
target_link_libraries(test_table_tool PRIVATE jetshape_runtime jetshape_warnings)
if(TARGET jetshape_auth_mbedtls)
  target_compile_definitions(test_table_tool PRIVATE JET_TOOL_AUTH)
  target_link_libraries(test_table_tool PRIVATE jetshape_auth_mbedtls)
endif()

# Generated-table tests: host_tests/generated/; re-solver tests: host_tests/resolve/.
add_subdirectory(generated)
add_subdirectory(resolve)
