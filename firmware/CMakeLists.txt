# jetshape C runtime: the hand-written firmware modules as one static library.
#
# Used two ways: added with add_subdirectory() by host_tests/ and by the CMake
# package (firmware/cmake/jetshapeConfig.cmake, as jetshape::runtime), or
# configured on its own.
cmake_minimum_required(VERSION 3.16)
project(jetshape_runtime LANGUAGES C)

# The flags of docs/design.md "C conventions" live in one INTERFACE target so the
# runtime, the host tests and generated sources are all held to the same bar.
# Warnings only, for C and C++ alike: the dialect stays the one of the target
# that links it (the runtime's own is C99, below; a firmware's is its own).
# Guarded because a parent project may add this directory more than once.
if(NOT TARGET jetshape_warnings)
  add_library(jetshape_warnings INTERFACE)
  target_compile_options(jetshape_warnings INTERFACE
    $<$<OR:$<COMPILE_LANG_AND_ID:C,GNU,Clang,AppleClang>,$<COMPILE_LANG_AND_ID:CXX,GNU,Clang,AppleClang>>:
      -Wall -Wextra -Wpedantic -Wconversion -Wshadow -Werror>)
  add_library(jetshape::warnings ALIAS jetshape_warnings)
endif()

# Explicit source list: no globbing, so a stray file never slips into flight code.
set(JETSHAPE_RUNTIME_SOURCES
  jet_scheduler.c
  jet_crc32.c
  jet_pulse.c   # the minimum on/off rule, for the validator and the re-solver
  jet_auth.c    # the MAC hook's constant-time compare (authenticated tables)
  jet_table_image.c # the image codec: validate, encode, sign
  jet_table_store.c # slots, staging, activation, revert, recovery
  jet_table_load.c # encode -> stage -> activate: the glue around the store
  jet_resolve.c # on-board re-solve: statuses, integer edge builder (docs/resolve.md)
  jet_lu.c      # its solver core in double (jet_real.h) ...
  jet_newton.c
  jet_onboard.c # the re-solver's driver, fed by a spec's generated model (jet_onboard.h)
  jet_lu_f.c    # ... and in float
  jet_newton_f.c
  jet_onboard_f.c
)
list(TRANSFORM JETSHAPE_RUNTIME_SOURCES PREPEND "${CMAKE_CURRENT_SOURCE_DIR}/")

add_library(jetshape_runtime STATIC ${JETSHAPE_RUNTIME_SOURCES})
add_library(jetshape::runtime ALIAS jetshape_runtime)
target_include_directories(jetshape_runtime PUBLIC "${CMAKE_CURRENT_SOURCE_DIR}")
# The runtime is ISO C99 whatever the project's default dialect (its headers are
# valid in every dialect and in C++: host_tests/build-dialect-matrix).
set_target_properties(jetshape_runtime PROPERTIES
  C_STANDARD 99 C_STANDARD_REQUIRED ON C_EXTENSIONS OFF)
target_link_libraries(jetshape_runtime PRIVATE jetshape_warnings)
# The float build of the solver core promotes nothing to double.
set_source_files_properties("${CMAKE_CURRENT_SOURCE_DIR}/jet_lu_f.c" "${CMAKE_CURRENT_SOURCE_DIR}/jet_newton_f.c"
  "${CMAKE_CURRENT_SOURCE_DIR}/jet_onboard_f.c"
  TARGET_DIRECTORY jetshape_runtime
  PROPERTIES COMPILE_OPTIONS "$<$<COMPILE_LANG_AND_ID:C,GNU,Clang,AppleClang>:-Wdouble-promotion>")

# The mbed TLS adapter of the MAC hook (auth/jet_auth_mbedtls.h), outside the
# runtime: built where an mbed TLS for this compiler is found (the host's
# libmbedtls-dev, or a firmware's own build given with
# -DJETSHAPE_MBEDTLS_INCLUDE_DIR=... -DJETSHAPE_MBEDCRYPTO_LIBRARY=...).
# Not part of `all`: it is built only for a target that links it.
if(NOT CMAKE_CROSSCOMPILING) # a cross build never links the host's library
  find_path(JETSHAPE_MBEDTLS_INCLUDE_DIR mbedtls/sha256.h)
  find_library(JETSHAPE_MBEDCRYPTO_LIBRARY mbedcrypto)
endif()
if(JETSHAPE_MBEDTLS_INCLUDE_DIR AND JETSHAPE_MBEDCRYPTO_LIBRARY AND NOT TARGET jetshape_auth_mbedtls)
  add_library(jetshape_auth_mbedtls STATIC EXCLUDE_FROM_ALL "${CMAKE_CURRENT_SOURCE_DIR}/auth/jet_auth_mbedtls.c")
  add_library(jetshape::auth_mbedtls ALIAS jetshape_auth_mbedtls)
  target_include_directories(jetshape_auth_mbedtls PUBLIC "${CMAKE_CURRENT_SOURCE_DIR}/auth")
  target_include_directories(jetshape_auth_mbedtls SYSTEM PRIVATE "${JETSHAPE_MBEDTLS_INCLUDE_DIR}")
  target_link_libraries(jetshape_auth_mbedtls PUBLIC jetshape_runtime "${JETSHAPE_MBEDCRYPTO_LIBRARY}"
                                              PRIVATE jetshape_warnings)
  set_target_properties(jetshape_auth_mbedtls PROPERTIES C_STANDARD 99 C_STANDARD_REQUIRED ON C_EXTENSIONS OFF)
endif()
