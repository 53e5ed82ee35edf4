# jetshape.cmake - run the jetshape generator as a build step.
#
#   include(<jetshape>/firmware/cmake/jetshape.cmake)
#   add_executable(fw main.c)
#   jetshape_add_table(fw SPEC slew.toml [PREFIX <p>] [OUTPUT_DIR <dir>])
#
# jetshape_add_table adds a custom command that runs
#   <JETSHAPE_PYTHON> -m jetshape.cli generate <spec> -o <dir>
# writing <dir>/<p>_table.c, <p>_table.h, <p>_config.h and manifest.json,
# adds the .c/.h files to <target>, <dir> to its include path, and links the
# runtime (jetshape_runtime, added from ../ if the project has not already).
# The command depends on the spec, every generator/jetshape/*.py and every
# templates/*.j2, so it runs when one of those changes and only then.
#
#   SPEC        the spec (TOML); relative to CMAKE_CURRENT_SOURCE_DIR
#   PREFIX      the symbol prefix of the generated files. The generator takes
#               it from the spec's [output] prefix; given here it must equal
#               that (it is checked at configure time). Default: the spec's.
#   OUTPUT_DIR  default ${CMAKE_CURRENT_BINARY_DIR}/jetshape/<prefix>
#
# Which Python: the cache variable JETSHAPE_PYTHON, a Python that can import
# jetshape's dependencies (e.g. <jetshape>/.venv/bin/python, made by `make`).
# Default: <jetshape>/.venv/bin/python if it exists, else the Python 3.11+
# CMake finds. The generator's sources in this tree are put first on
# PYTHONPATH, so the generator that runs is the one the command depends on.
include_guard(GLOBAL)

get_filename_component(JETSHAPE_ROOT "${CMAKE_CURRENT_LIST_DIR}/../.." ABSOLUTE)

if(NOT JETSHAPE_PYTHON)
  if(EXISTS "${JETSHAPE_ROOT}/.venv/bin/python")
    set(_jet_default_python "${JETSHAPE_ROOT}/.venv/bin/python")
  else()
    find_package(Python3 3.11 COMPONENTS Interpreter REQUIRED)
    set(_jet_default_python "${Python3_EXECUTABLE}")
  endif()
  set(JETSHAPE_PYTHON "${_jet_default_python}" CACHE FILEPATH
    "Python interpreter that runs the jetshape generator" FORCE)
endif()

function(jetshape_add_table target)
  cmake_parse_arguments(PARSE_ARGV 1 J "" "SPEC;PREFIX;OUTPUT_DIR" "")
  if(J_UNPARSED_ARGUMENTS)
    message(FATAL_ERROR "jetshape_add_table: unknown arguments ${J_UNPARSED_ARGUMENTS}")
  endif()
  if(NOT TARGET ${target})
    message(FATAL_ERROR "jetshape_add_table: ${target} is not a target")
  endif()
  if(NOT J_SPEC)
    message(FATAL_ERROR "jetshape_add_table: SPEC is required")
  endif()
  get_filename_component(spec "${J_SPEC}" ABSOLUTE BASE_DIR "${CMAKE_CURRENT_SOURCE_DIR}")
  if(NOT EXISTS "${spec}")
    message(FATAL_ERROR "jetshape_add_table: no spec ${spec}")
  endif()

  # The file names depend on the spec's prefix: read it now, and configure
  # again whenever the spec changes (the prefix may have).
  set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS "${spec}")
  execute_process(
    COMMAND "${JETSHAPE_PYTHON}" -c
      "import sys, tomllib; d = tomllib.load(open(sys.argv[1], 'rb')); print(d['output']['prefix'] + (';onboard' if 'onboard' in d else ''))"
      "${spec}"
    OUTPUT_VARIABLE spec_fields OUTPUT_STRIP_TRAILING_WHITESPACE
    ERROR_VARIABLE prefix_error RESULT_VARIABLE prefix_rc)
  list(GET spec_fields 0 spec_prefix)
  list(LENGTH spec_fields n_fields)
  if(NOT prefix_rc EQUAL 0 OR spec_prefix STREQUAL "")
    message(FATAL_ERROR "jetshape_add_table: cannot read [output] prefix of ${spec} "
                        "with ${JETSHAPE_PYTHON}: ${prefix_error}")
  endif()
  if(J_PREFIX AND NOT J_PREFIX STREQUAL spec_prefix)
    message(FATAL_ERROR "jetshape_add_table: PREFIX ${J_PREFIX} differs from "
                        "[output] prefix = \"${spec_prefix}\" in ${spec}")
  endif()
  set(prefix "${spec_prefix}")
  if(J_OUTPUT_DIR)
    get_filename_component(dir "${J_OUTPUT_DIR}" ABSOLUTE BASE_DIR "${CMAKE_CURRENT_BINARY_DIR}")
  else()
    set(dir "${CMAKE_CURRENT_BINARY_DIR}/jetshape/${prefix}")
  endif()

  file(GLOB generator_sources CONFIGURE_DEPENDS "${JETSHAPE_ROOT}/generator/jetshape/*.py")
  file(GLOB templates CONFIGURE_DEPENDS "${JETSHAPE_ROOT}/templates/*.j2")
  set(outputs
    "${dir}/${prefix}_table.c" "${dir}/${prefix}_table.h"
    "${dir}/${prefix}_config.h" "${dir}/manifest.json")
  set(sources "${dir}/${prefix}_table.c" "${dir}/${prefix}_table.h" "${dir}/${prefix}_config.h")
  # A spec with [onboard] also gets the re-solver (docs/resolve.md).
  if(n_fields GREATER 1)
    foreach(f resolve.c resolve.h resolve_casadi.c resolve_casadi.h)
      list(APPEND outputs "${dir}/${prefix}_${f}")
      list(APPEND sources "${dir}/${prefix}_${f}")
    endforeach()
  endif()
  add_custom_command(
    OUTPUT ${outputs}
    COMMAND "${CMAKE_COMMAND}" -E env "PYTHONPATH=${JETSHAPE_ROOT}/generator"
            "${JETSHAPE_PYTHON}" -m jetshape.cli generate "${spec}" -o "${dir}"
    # The generator may leave an unchanged file untouched: mark all outputs
    # new, so the build tool sees this step done and does not rerun it.
    COMMAND "${CMAKE_COMMAND}" -E touch ${outputs}
    DEPENDS "${spec}" ${generator_sources} ${templates}
    COMMENT "jetshape: generating ${prefix} tables from ${J_SPEC}"
    VERBATIM)

  target_sources(${target} PRIVATE ${sources})
  target_include_directories(${target} PRIVATE "${dir}")
  if(NOT TARGET jetshape_runtime)
    add_subdirectory("${JETSHAPE_ROOT}/firmware" "${CMAKE_BINARY_DIR}/jetshape_runtime")
  endif()
  target_link_libraries(${target} PRIVATE jetshape_runtime)
  if(n_fields GREATER 1)
    # The re-solver calls sin, cos and floor; libm is separate on glibc and newlib.
    find_library(JETSHAPE_LIBM m)
    if(JETSHAPE_LIBM)
      target_link_libraries(${target} PRIVATE "${JETSHAPE_LIBM}")
    endif()
  endif()
endfunction()
