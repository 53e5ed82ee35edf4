# CMake toolchain file: arm-none-eabi-gcc for a Cortex-M4F (ARMv7E-M, FPv4-SP
# single-precision FPU, hard-float calling convention).
#
#   cmake -S <project> -B <build> \
#         -DCMAKE_TOOLCHAIN_FILE=<jetshape>/firmware/cmake/arm-none-eabi.cmake
#
# Only the compiler and the CPU flags are set here. What to link (startup code,
# linker script, C library specs) is the project's business: see
# firmware/target/CMakeLists.txt for the MPS2-AN386 board used under QEMU.
# The compiler can be given another prefix (e.g. a toolchain outside PATH)
# with -DJETSHAPE_ARM_TOOLCHAIN_PREFIX=/opt/gcc-arm/bin/arm-none-eabi-
set(CMAKE_SYSTEM_NAME Generic)
set(CMAKE_SYSTEM_PROCESSOR arm)

set(JETSHAPE_ARM_TOOLCHAIN_PREFIX "arm-none-eabi-" CACHE STRING
  "Prefix of the cross tools (arm-none-eabi-gcc, -size, -objcopy)")
set(CMAKE_C_COMPILER "${JETSHAPE_ARM_TOOLCHAIN_PREFIX}gcc")
set(CMAKE_ASM_COMPILER "${JETSHAPE_ARM_TOOLCHAIN_PREFIX}gcc")
set(CMAKE_OBJCOPY "${JETSHAPE_ARM_TOOLCHAIN_PREFIX}objcopy" CACHE FILEPATH "objcopy")
set(CMAKE_SIZE "${JETSHAPE_ARM_TOOLCHAIN_PREFIX}size" CACHE FILEPATH "size")

# A bare-metal compiler cannot link a test program without startup code and a
# linker script, so CMake's compiler checks build a static library instead.
set(CMAKE_TRY_COMPILE_TARGET_TYPE STATIC_LIBRARY)

# Cortex-M4F, hard float. These flags also select newlib's matching multilib
# (thumb/v7e-m+fp/hard), so they must reach the link line as well.
set(JETSHAPE_CPU_FLAGS "-mcpu=cortex-m4 -mthumb -mfloat-abi=hard -mfpu=fpv4-sp-d16")
set(CMAKE_C_FLAGS_INIT "${JETSHAPE_CPU_FLAGS} -ffunction-sections -fdata-sections")
set(CMAKE_ASM_FLAGS_INIT "${JETSHAPE_CPU_FLAGS}")
set(CMAKE_EXE_LINKER_FLAGS_INIT "${JETSHAPE_CPU_FLAGS} -Wl,--gc-sections")

# Without a build type CMake compiles at -O0: examples/firmware without its
# own default takes 58004 bytes of text at -O0 against 48156 at -Os
# (arm-none-eabi-size), and -O0 is not the code that should fly. A cross
# build therefore defaults to MinSizeRel (-Os); a project's own
# -DCMAKE_BUILD_TYPE=..., even an empty one, and multi-config generators are
# left alone.
get_property(_jetshape_multi_config GLOBAL PROPERTY GENERATOR_IS_MULTI_CONFIG)
if(NOT DEFINED CMAKE_BUILD_TYPE AND NOT _jetshape_multi_config)
  set(CMAKE_BUILD_TYPE MinSizeRel CACHE STRING "Build type (the jetshape cross toolchain's default: MinSizeRel, -Os)")
endif()

# Headers and libraries come from the cross toolchain; programs from the host.
set(CMAKE_FIND_ROOT_PATH_MODE_PROGRAM NEVER)
set(CMAKE_FIND_ROOT_PATH_MODE_LIBRARY ONLY)
set(CMAKE_FIND_ROOT_PATH_MODE_INCLUDE ONLY)
set(CMAKE_FIND_ROOT_PATH_MODE_PACKAGE ONLY)
