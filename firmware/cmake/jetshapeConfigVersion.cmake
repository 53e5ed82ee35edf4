# Version of the jetshape CMake package, from VERSION beside this file (the
# version pyproject.toml gives the Python package too). A request for X.Y is
# met by X.Y.Z with the same major version (for 0.x: the same minor, as 0.x
# releases may break the interface) that is not older.
file(STRINGS "${CMAKE_CURRENT_LIST_DIR}/VERSION" PACKAGE_VERSION LIMIT_COUNT 1)
string(STRIP "${PACKAGE_VERSION}" PACKAGE_VERSION)

set(PACKAGE_VERSION_COMPATIBLE FALSE)
set(PACKAGE_VERSION_EXACT FALSE)
if(NOT PACKAGE_FIND_VERSION)
  set(PACKAGE_VERSION_COMPATIBLE TRUE)
else()
  string(REGEX MATCH "^([0-9]+)\\.([0-9]+)" _jet_ours "${PACKAGE_VERSION}")
  set(_jet_major "${CMAKE_MATCH_1}")
  set(_jet_minor "${CMAKE_MATCH_2}")
  if(PACKAGE_FIND_VERSION_MAJOR EQUAL _jet_major
     AND (_jet_major GREATER 0 OR PACKAGE_FIND_VERSION_MINOR EQUAL _jet_minor)
     AND NOT PACKAGE_VERSION VERSION_LESS PACKAGE_FIND_VERSION)
    set(PACKAGE_VERSION_COMPATIBLE TRUE)
  endif()
  if(PACKAGE_VERSION VERSION_EQUAL PACKAGE_FIND_VERSION)
    set(PACKAGE_VERSION_EXACT TRUE)
  endif()
endif()
