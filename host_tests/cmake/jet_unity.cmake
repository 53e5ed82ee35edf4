# The two ways both test projects (host_tests, host_tests/target) build Unity:
# from a Unity source tree, or from jetshape's compatible harness. Each
# defines the target jetshape_unity_impl and sets JETSHAPE_UNITY_CHOSEN in the
# caller's scope. The tests use TEST_ASSERT_DOUBLE_WITHIN, which real Unity
# only provides when library and tests are compiled with UNITY_INCLUDE_DOUBLE.
include_guard(GLOBAL)
set(JETSHAPE_UNITY_DEFINITIONS UNITY_INCLUDE_DOUBLE)
set(_jet_unity_harness_dir "${CMAKE_CURRENT_LIST_DIR}/../unity_compat")

# Third-party code: compiled with its own flags, not our -Werror; its
# warnings are not ours to fix.
function(jet_unity_from_source dir)
  add_library(jetshape_unity_impl STATIC "${dir}/src/unity.c")
  target_include_directories(jetshape_unity_impl SYSTEM PUBLIC "${dir}/src")
  target_compile_definitions(jetshape_unity_impl PUBLIC ${JETSHAPE_UNITY_DEFINITIONS})
  set_target_properties(jetshape_unity_impl PROPERTIES C_STANDARD 99 C_EXTENSIONS OFF)
endfunction()

# A source tree the user named: a wrong path is an error, not a fall-through.
macro(jet_unity_from_user_source dir)
  if(NOT EXISTS "${dir}/src/unity.c")
    message(FATAL_ERROR "UNITY_SOURCE_DIR=${dir} has no src/unity.c")
  endif()
  jet_unity_from_source("${dir}")
  set(JETSHAPE_UNITY_CHOSEN "Unity sources at ${dir}")
endmacro()

# Our harness: held to the project's own warning flags.
macro(jet_unity_harness)
  add_library(jetshape_unity_impl STATIC "${_jet_unity_harness_dir}/unity.c")
  target_include_directories(jetshape_unity_impl PUBLIC "${_jet_unity_harness_dir}")
  target_compile_definitions(jetshape_unity_impl PUBLIC ${JETSHAPE_UNITY_DEFINITIONS})
  set_target_properties(jetshape_unity_impl PROPERTIES C_STANDARD 99 C_EXTENSIONS OFF)
  target_link_libraries(jetshape_unity_impl PRIVATE jetshape_warnings)
  set(JETSHAPE_UNITY_CHOSEN "jetshape's Unity-compatible harness (host_tests/unity_compat)")
endmacro()
