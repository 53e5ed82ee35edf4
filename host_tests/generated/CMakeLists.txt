# Generated-table host tests: for every example spec with an [output] section,
# run `jetshape generate` at build time into this build folder, turn its
# manifest into expected.h, and compile test_generated.c against the
# generated table and the runtime (see test_generated.c for what it checks).
#
# Needs JETSHAPE_PYTHON (the Makefile's ctest target passes the venv's).

if(NOT JETSHAPE_PYTHON)
  message(WARNING "jetshape: JETSHAPE_PYTHON not set; generated-table tests skipped "
                  "(configure with -DJETSHAPE_PYTHON=/path/to/python, or use `make ctest`)")
  return()
endif()

set(_jet_root "${CMAKE_CURRENT_SOURCE_DIR}/../..")
get_filename_component(_jet_root "${_jet_root}" ABSOLUTE)

# Not sources, only what the generated files depend on: any change to the
# generator, its templates or this test's header writer regenerates them.
file(GLOB _jet_generator_deps CONFIGURE_DEPENDS
  "${_jet_root}/generator/jetshape/*.py"
  "${_jet_root}/templates/*.j2")
list(APPEND _jet_generator_deps "${CMAKE_CURRENT_SOURCE_DIR}/manifest_to_header.py")

file(GLOB _jet_specs CONFIGURE_DEPENDS "${_jet_root}/examples/*.toml")
list(SORT _jet_specs)

foreach(_spec IN LISTS _jet_specs)
  get_filename_component(_name "${_spec}" NAME_WE)
  # The generated file names carry output.prefix; read it from the spec so
  # the build knows them before the generator runs.
  file(STRINGS "${_spec}" _prefix_line REGEX "^[ \t]*prefix[ \t]*=[ \t]*\"[a-z][a-z0-9_]*\"")
  if(NOT _prefix_line)
    message(STATUS "jetshape: ${_name}.toml has no [output] prefix; no generated-table test for it")
    continue()
  endif()
  string(REGEX REPLACE ".*\"([a-z][a-z0-9_]*)\".*" "\\1" _prefix "${_prefix_line}")

  set(_out "${CMAKE_CURRENT_BINARY_DIR}/${_name}")
  set(_generated
    "${_out}/${_prefix}_table.c" "${_out}/${_prefix}_table.h"
    "${_out}/${_prefix}_config.h" "${_out}/manifest.json")
  add_custom_command(
    OUTPUT ${_generated} "${_out}/expected.h"
    COMMAND "${JETSHAPE_PYTHON}" -m jetshape generate "${_spec}" -o "${_out}"
    COMMAND "${JETSHAPE_PYTHON}" "${CMAKE_CURRENT_SOURCE_DIR}/manifest_to_header.py"
            "${_out}/manifest.json" "${_out}/expected.h"
    DEPENDS "${_spec}" ${_jet_generator_deps}
    COMMENT "jetshape generate ${_name}.toml"
    VERBATIM)

  jet_add_unity_test(NAME test_generated_${_name}
    SOURCES "${CMAKE_CURRENT_SOURCE_DIR}/test_generated.c" "${_out}/${_prefix}_table.c"
            "${_out}/expected.h"
    INCLUDE_DIRS "${_out}"
    LABELS generated)
endforeach()
