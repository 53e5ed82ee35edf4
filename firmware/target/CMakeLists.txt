# jetshape bare-metal target support: the MPS2-AN386 board (Cortex-M4F) as
# modelled by qemu-system-arm -M mps2-an386.
#
# Defines jetshape_target_mps2_an386, an OBJECT library: vector table and
# reset handler, newlib system-call hooks, semihosting, and (as INTERFACE link
# options) the linker script. A program links it and gets startup code,
# printf through semihosting, and exit(status) ending QEMU with that status:
#
#   add_subdirectory(<jetshape>/firmware/target <bin>/jetshape_target)
#   target_link_libraries(my_program PRIVATE jetshape_target_mps2_an386)
#
# Needs the toolchain file firmware/cmake/arm-none-eabi.cmake.
# C library: the full newlib (not newlib-nano): the tests print intmax_t
# (%jd) and doubles (%.17g), which nano's printf does not format; code size
# is not a concern in the 4 MiB of the board (bench/size measures the runtime
# on its own). -DJETSHAPE_TARGET_NANO=ON links newlib-nano instead.
if(NOT TARGET jetshape_target_mps2_an386)
  option(JETSHAPE_TARGET_NANO "Link newlib-nano instead of the full newlib" OFF)

  add_library(jetshape_target_mps2_an386 OBJECT
    "${CMAKE_CURRENT_LIST_DIR}/jet_startup.c"
    "${CMAKE_CURRENT_LIST_DIR}/jet_target_syscalls.c"
    "${CMAKE_CURRENT_LIST_DIR}/jet_semihost.c")
  target_include_directories(jetshape_target_mps2_an386 PUBLIC "${CMAKE_CURRENT_LIST_DIR}")
  set_target_properties(jetshape_target_mps2_an386 PROPERTIES
    C_STANDARD 99 C_STANDARD_REQUIRED ON C_EXTENSIONS OFF)
  if(TARGET jetshape_warnings)
    target_link_libraries(jetshape_target_mps2_an386 PRIVATE jetshape_warnings)
  endif()
  target_compile_options(jetshape_target_mps2_an386 PRIVATE -Wdouble-promotion)

  set(_jet_ld "${CMAKE_CURRENT_LIST_DIR}/mps2_an386.ld")
  # Our reset handler is the only startup code (-nostartfiles: no crt0).
  target_link_options(jetshape_target_mps2_an386 INTERFACE
    "-T${_jet_ld}" -nostartfiles "-Wl,-Map=$<TARGET_PROPERTY:NAME>.map")
  if(JETSHAPE_TARGET_NANO)
    target_link_options(jetshape_target_mps2_an386 INTERFACE --specs=nano.specs)
  endif()
  # Relink when the linker script changes.
  set_property(TARGET jetshape_target_mps2_an386 APPEND PROPERTY
    INTERFACE_LINK_DEPENDS "${_jet_ld}")
endif()
