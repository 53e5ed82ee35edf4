# Re-solver host tests (docs/resolve.md): for every example spec with an
# [onboard] section, make_resolve.py generates the re-solver in double and in
# float plus expected.h (grid across the envelope, from the Python solver);
# test_resolve.c is compiled against each. The generated re-solver sources
# are held to the project's flags, plus -Wdouble-promotion in float builds.
if(NOT JETSHAPE_PYTHON)
  message(WARNING "jetshape: JETSHAPE_PYTHON not set; re-solver tests skipped")
  return()
endif()

set(_jet_root "${CMAKE_CURRENT_SOURCE_DIR}/../..")
get_filename_component(_jet_root "${_jet_root}" ABSOLUTE)
file(GLOB _jet_rs_deps CONFIGURE_DEPENDS
  "${_jet_root}/generator/jetshape/*.py" "${_jet_root}/templates/*.j2")
list(APPEND _jet_rs_deps "${CMAKE_CURRENT_SOURCE_DIR}/make_resolve.py")

file(GLOB _jet_specs CONFIGURE_DEPENDS "${_jet_root}/examples/*.toml")
list(SORT _jet_specs)
foreach(_spec IN LISTS _jet_specs)
  get_filename_component(_name "${_spec}" NAME_WE)
  file(STRINGS "${_spec}" _onboard REGEX "^\\[onboard\\]")
  file(STRINGS "${_spec}" _prefix_line REGEX "^[ \t]*prefix[ \t]*=[ \t]*\"[a-z][a-z0-9_]*\"")
  if(NOT _onboard OR NOT _prefix_line)
    continue()
  endif()
  string(REGEX REPLACE ".*\"([a-z][a-z0-9_]*)\".*" "\\1" _prefix "${_prefix_line}")
  set(_out "${CMAKE_CURRENT_BINARY_DIR}/${_name}")
  set(_outputs "")
  foreach(_real double float)
    foreach(_f _resolve.c _resolve.h _resolve_casadi.c _resolve_casadi.h _table.c)
      list(APPEND _outputs "${_out}/${_real}/${_prefix}${_f}")
    endforeach()
    list(APPEND _outputs "${_out}/${_real}/expected.h")
  endforeach()
  add_custom_command(
    OUTPUT ${_outputs}
    COMMAND "${JETSHAPE_PYTHON}" "${CMAKE_CURRENT_SOURCE_DIR}/make_resolve.py" "${_spec}" "${_out}"
    DEPENDS "${_spec}" ${_jet_rs_deps}
    COMMENT "jetshape: re-solver and expected grid for ${_name}.toml"
    VERBATIM)
  # One target owns the command: the double and the float test both use its
  # outputs, and two targets running one custom command race in a parallel build.
  add_custom_target(generate_resolve_${_name} DEPENDS ${_outputs})
  foreach(_real double float)
    set(_dir "${_out}/${_real}")
    set(_gen "${_dir}/${_prefix}_resolve.c" "${_dir}/${_prefix}_resolve_casadi.c")
    jet_add_unity_test(NAME test_resolve_${_name}_${_real}
      SOURCES "${CMAKE_CURRENT_SOURCE_DIR}/test_resolve.c" ${_gen} "${_dir}/${_prefix}_table.c"
              "${_dir}/expected.h"
      INCLUDE_DIRS "${_dir}"
      LABELS resolve)
    add_dependencies(test_resolve_${_name}_${_real} generate_resolve_${_name})
    if(_real STREQUAL "float")
      set_source_files_properties(${_gen} TARGET_DIRECTORY test_resolve_${_name}_${_real}
        PROPERTIES COMPILE_OPTIONS "-Wdouble-promotion")
    endif()
  endforeach()
endforeach()
