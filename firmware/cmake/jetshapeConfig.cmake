# jetshapeConfig.cmake - the jetshape CMake package: the C runtime, the
# MPS2-AN386 board support, and jetshape_add_table(), the build step that runs
# the generator.
#
#   # configure with -Djetshape_DIR="$(jetshape --cmake-dir)"
#   find_package(jetshape 0.2 CONFIG REQUIRED [COMPONENTS mps2_an386])
#   add_executable(fw main.c)
#   jetshape_add_table(fw SPEC slew.toml [PREFIX <p>] [OUTPUT_DIR <dir>] [ALLOW_UNCERTIFIED]
#                      [REQUIRE_AUTHENTICATION])
#
# `jetshape --cmake-dir` (or `python -m jetshape --cmake-dir`) prints this
# folder: inside the installed package, or firmware/cmake/ of a checkout with
# an editable install (`make` makes one in .venv). Cross builds for the
# Cortex-M4F take the toolchain file beside this one:
#   -DCMAKE_TOOLCHAIN_FILE="$(jetshape --cmake-dir)/arm-none-eabi.cmake"
#
# Targets:
#   jetshape::runtime     the C runtime (jet_*.c), a static library
#   jetshape::warnings    the project's warning flags (INTERFACE)
#   jetshape::mps2_an386  with COMPONENTS mps2_an386 (cross builds): startup
#                         code, linker script, semihosting (firmware/target)
#
# jetshape_add_table adds a custom command that runs
#   <JETSHAPE_PYTHON> -m jetshape generate <spec> -o <dir>
# writing <dir>/<p>_table.c, <p>_table.h, <p>_config.h and manifest.json (and,
# for a spec with [onboard], the re-solver <p>_resolve*.c/.h), adds the .c/.h
# files to <target>, <dir> to its include path, links jetshape::runtime, and
# libm (by name, `m`, which the compiler driver resolves also for newlib) when
# the spec has [onboard]. The command depends on the spec and on the sources
# and templates of the jetshape that JETSHAPE_PYTHON imports, so it runs when
# one of those changes and only then.
#
#   SPEC        the spec (TOML); relative to CMAKE_CURRENT_SOURCE_DIR
#   PREFIX      the symbol prefix of the generated files. The generator takes
#               it from the spec's [output] prefix; given here it must equal
#               that (it is checked at configure time). Default: the spec's.
#   OUTPUT_DIR  default ${CMAKE_CURRENT_BINARY_DIR}/jetshape/<prefix>
#   ALLOW_UNCERTIFIED  generate even when the solution is not certified
#               time-optimal (or is slower than the LP bound): the table then
#               has <PREFIX>_CERTIFIED 0 in <p>_config.h. Without it such a
#               spec fails the build with the generator's message naming it.
#   REQUIRE_AUTHENTICATION  <PREFIX>_TABLE_LIMITS(...) in <p>_config.h accept
#               only authenticated (v2) images (generate
#               --require-authentication), as [output] require_authentication
#               = true in the spec does.
#   SHRINK_ENVELOPE  for a spec with [onboard]: where the envelope check fails
#               or its start table would exceed onboard.max_table_bytes,
#               generate for the largest verified box that fits (generate
#               --shrink-envelope; the manifest and the build log say so)
#               instead of failing the build.
#
# Where the generator keeps its [onboard] envelope checks (cache variable
# JETSHAPE_CACHE_DIR; generate --cache-dir, docs/resolve.md): a second build
# directory or a re-configure of the same spec with the same jetshape and
# compiler does not check again. Empty (the default): $JETSHAPE_CACHE_DIR of
# the build's environment, else the user's cache ($XDG_CACHE_HOME/jetshape or
# ~/.cache/jetshape). OFF: check every time (--no-cache).
#
# Which Python runs the generator (cache variable JETSHAPE_PYTHON), first hit:
#   1. -DJETSHAPE_PYTHON=...
#   2. the Python of the installation this package is part of
#      (<prefix>/bin/python3 for <prefix>/lib/python3.N/site-packages/jetshape)
#   3. in a checkout: its .venv/bin/python
#   4. the Python 3.11+ CMake finds (an activated virtual environment first)
# At configure time that Python must import the generator with its
# dependencies and report this package's version; otherwise find_package
# fails with the reason, before anything is built.
include_guard(GLOBAL)

get_filename_component(_jet_runtime_dir "${CMAKE_CURRENT_LIST_DIR}/.." ABSOLUTE)
file(STRINGS "${CMAKE_CURRENT_LIST_DIR}/VERSION" _jet_version LIMIT_COUNT 1)
string(STRIP "${_jet_version}" _jet_version)

macro(_jet_not_found)
  string(CONCAT jetshape_NOT_FOUND_MESSAGE ${ARGN})
  set(jetshape_FOUND FALSE)
  return()
endmacro()

# ---------------------------------------------------------------- Python
if(NOT JETSHAPE_PYTHON)
  set(_jet_python "")
  string(REGEX MATCH "^(.*)/lib/python3\\.[0-9]+/(site|dist)-packages/jetshape/runtime/cmake$"
         _jet_site "${CMAKE_CURRENT_LIST_DIR}")
  if(_jet_site AND EXISTS "${CMAKE_MATCH_1}/bin/python3")
    set(_jet_python "${CMAKE_MATCH_1}/bin/python3")
  elseif(EXISTS "${_jet_runtime_dir}/../.venv/bin/python")
    get_filename_component(_jet_python "${_jet_runtime_dir}/../.venv/bin/python" ABSOLUTE)
  else()
    find_package(Python3 3.11 COMPONENTS Interpreter QUIET)
    if(NOT Python3_Interpreter_FOUND)
      _jet_not_found("no Python 3.11 or newer found to run the jetshape generator; "
                     "give the one jetshape is installed in with -DJETSHAPE_PYTHON=/path/to/python")
    endif()
    set(_jet_python "${Python3_EXECUTABLE}")
  endif()
  set(JETSHAPE_PYTHON "${_jet_python}" CACHE FILEPATH "Python interpreter that runs the jetshape generator")
endif()

# The generator must import with everything it needs (numpy, scipy, CasADi,
# Jinja2), and be this package's version: check now, not at build time.
execute_process(
  COMMAND "${JETSHAPE_PYTHON}" -c [[
import sys
try:
    import jetshape.emit.codegen
    from jetshape.util import resources, versions
except ImportError as e:
    sys.exit(f"cannot import the jetshape generator: {e}")
print(versions.jetshape_version())
print(resources.package_dir())
print(resources.templates_dir())
]]
  OUTPUT_VARIABLE _jet_probe ERROR_VARIABLE _jet_probe_error RESULT_VARIABLE _jet_probe_rc
  OUTPUT_STRIP_TRAILING_WHITESPACE ERROR_STRIP_TRAILING_WHITESPACE)
if(NOT _jet_probe_rc EQUAL 0)
  _jet_not_found("JETSHAPE_PYTHON=${JETSHAPE_PYTHON} cannot run the jetshape generator: "
                 "${_jet_probe_error}\nInstall jetshape ${_jet_version} into that Python "
                 "(pip install jetshape==${_jet_version}) or give another with -DJETSHAPE_PYTHON=...")
endif()
string(REPLACE "\n" ";" _jet_probe "${_jet_probe}")
list(GET _jet_probe 0 _jet_python_version)
list(GET _jet_probe 1 _jet_package_dir)
list(GET _jet_probe 2 _jet_templates_dir)
# For jetshape_add_table, wherever in the project it is called.
set(JETSHAPE_CACHE_DIR "" CACHE STRING
  "where jetshape generate keeps [onboard] envelope checks (empty: the user's cache; OFF: none)")
set(JETSHAPE_PACKAGE_DIR "${_jet_package_dir}" CACHE INTERNAL "jetshape's Python sources")
set(JETSHAPE_TEMPLATES_DIR "${_jet_templates_dir}" CACHE INTERNAL "jetshape's templates")
if(NOT _jet_python_version STREQUAL _jet_version)
  _jet_not_found("JETSHAPE_PYTHON=${JETSHAPE_PYTHON} imports jetshape ${_jet_python_version} "
                 "(${_jet_package_dir}), but this CMake package is jetshape ${_jet_version} "
                 "(${CMAKE_CURRENT_LIST_DIR}): the generated C would not match this runtime. "
                 "Use the CMake package of that Python's jetshape (-Djetshape_DIR=\"$(${JETSHAPE_PYTHON} -m jetshape --cmake-dir)\") "
                 "or give the Python of this one with -DJETSHAPE_PYTHON=...")
endif()

# --------------------------------------------------------------- targets
if(NOT TARGET jetshape_runtime)
  add_subdirectory("${_jet_runtime_dir}" "${CMAKE_BINARY_DIR}/jetshape_runtime")
endif()
foreach(_jet_component IN LISTS jetshape_FIND_COMPONENTS)
  if(_jet_component STREQUAL "mps2_an386")
    if(NOT TARGET jetshape_target_mps2_an386)
      add_subdirectory("${_jet_runtime_dir}/target" "${CMAKE_BINARY_DIR}/jetshape_target")
    endif()
    if(NOT TARGET jetshape::mps2_an386)
      add_library(jetshape::mps2_an386 ALIAS jetshape_target_mps2_an386)
    endif()
    set(jetshape_mps2_an386_FOUND TRUE)
  elseif(jetshape_FIND_REQUIRED_${_jet_component})
    _jet_not_found("unknown component ${_jet_component} (jetshape has: mps2_an386)")
  endif()
endforeach()

# ------------------------------------------------------ the build step
function(jetshape_add_table target)
  cmake_parse_arguments(PARSE_ARGV 1 J "ALLOW_UNCERTIFIED;REQUIRE_AUTHENTICATION;SHRINK_ENVELOPE" "SPEC;PREFIX;OUTPUT_DIR" "")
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

  # Every module of every stage package (jetshape/<stage>/*.py), not only the top level.
  file(GLOB_RECURSE generator_sources CONFIGURE_DEPENDS "${JETSHAPE_PACKAGE_DIR}/*.py")
  file(GLOB templates CONFIGURE_DEPENDS "${JETSHAPE_TEMPLATES_DIR}/*.j2")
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
  set(allow "")
  if(J_ALLOW_UNCERTIFIED)
    set(allow --allow-uncertified)
  endif()
  if(J_REQUIRE_AUTHENTICATION)
    list(APPEND allow --require-authentication)
  endif()
  if(JETSHAPE_CACHE_DIR STREQUAL "OFF")
    list(APPEND allow --no-cache)
  elseif(NOT JETSHAPE_CACHE_DIR STREQUAL "")
    list(APPEND allow --cache-dir "${JETSHAPE_CACHE_DIR}")
  endif()
  if(J_SHRINK_ENVELOPE)
    list(APPEND allow --shrink-envelope)
  endif()
  add_custom_command(
    OUTPUT ${outputs}
    COMMAND "${JETSHAPE_PYTHON}" -m jetshape generate "${spec}" -o "${dir}" ${allow}
    # The generator may leave an unchanged file untouched: mark all outputs
    # new, so the build tool sees this step done and does not rerun it.
    COMMAND "${CMAKE_COMMAND}" -E touch ${outputs}
    DEPENDS "${spec}" ${generator_sources} ${templates}
    COMMENT "jetshape: generating ${prefix} tables from ${J_SPEC}"
    VERBATIM)

  target_sources(${target} PRIVATE ${sources})
  target_include_directories(${target} PRIVATE "${dir}")
  target_link_libraries(${target} PRIVATE jetshape::runtime)
  if(n_fields GREATER 1 AND NOT MSVC)
    # The re-solver calls sin, cos and floor; libm is a separate library on
    # glibc and newlib. By name: the compiler driver knows where its C
    # library's libm is (find_library does not, under a cross toolchain
    # file's CMAKE_FIND_ROOT_PATH_MODE_LIBRARY ONLY).
    target_link_libraries(${target} PRIVATE m)
  endif()
endfunction()

set(jetshape_FOUND TRUE)
