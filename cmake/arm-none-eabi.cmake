# CMake toolchain for the Cortex-M4F firmware build (tests/target/, docs/firmware.md): Debian's
# gcc-arm-none-eabi with libnewlib-arm-none-eabi, hard-float single-precision FPU, no exceptions,
# no RTTI. Bare metal: the test programs bring their own startup and linker script.
#   cmake -S tests/target -B build/target -DCMAKE_TOOLCHAIN_FILE=cmake/arm-none-eabi.cmake
set(CMAKE_SYSTEM_NAME Generic)
set(CMAKE_SYSTEM_PROCESSOR arm)

find_program(BALCAL_ARM_GXX arm-none-eabi-g++)
if(NOT BALCAL_ARM_GXX)
  message(FATAL_ERROR "arm-none-eabi-g++ not found: the firmware build needs Debian's "
                      "gcc-arm-none-eabi and libnewlib-arm-none-eabi (scripts/bootstrap installs them)")
endif()
get_filename_component(balcal_arm_bin ${BALCAL_ARM_GXX} DIRECTORY)
set(CMAKE_C_COMPILER ${balcal_arm_bin}/arm-none-eabi-gcc)
set(CMAKE_CXX_COMPILER ${BALCAL_ARM_GXX})
set(CMAKE_ASM_COMPILER ${balcal_arm_bin}/arm-none-eabi-gcc)
set(CMAKE_NM ${balcal_arm_bin}/arm-none-eabi-nm)
set(CMAKE_OBJDUMP ${balcal_arm_bin}/arm-none-eabi-objdump)
set(CMAKE_READELF ${balcal_arm_bin}/arm-none-eabi-readelf)
set(CMAKE_SIZE ${balcal_arm_bin}/arm-none-eabi-size)
# No host libraries, no test executables at configure time (they could not run).
set(CMAKE_TRY_COMPILE_TARGET_TYPE STATIC_LIBRARY)

# The CPU flags, also as a list for projects that add them to their targets themselves (a
# CMAKE_CXX_FLAGS given on the command line replaces the *_INIT values: tests/target/ does not
# rely on them).
set(BALCAL_ARM_CPU_FLAGS -mcpu=cortex-m4 -mthumb -mfpu=fpv4-sp-d16 -mfloat-abi=hard)
set(BALCAL_ARM_CXX_FLAGS ${BALCAL_ARM_CPU_FLAGS} -fno-exceptions -fno-rtti)
list(JOIN BALCAL_ARM_CPU_FLAGS " " balcal_arm_cpu)
set(CMAKE_C_FLAGS_INIT "${balcal_arm_cpu}")
set(CMAKE_CXX_FLAGS_INIT "${balcal_arm_cpu} -fno-exceptions -fno-rtti")
set(CMAKE_ASM_FLAGS_INIT "${balcal_arm_cpu}")

set(CMAKE_FIND_ROOT_PATH_MODE_PROGRAM NEVER)
set(CMAKE_FIND_ROOT_PATH_MODE_LIBRARY ONLY)
set(CMAKE_FIND_ROOT_PATH_MODE_INCLUDE ONLY)
set(CMAKE_FIND_ROOT_PATH_MODE_PACKAGE ONLY)
