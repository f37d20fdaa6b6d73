# Cross toolchain for 32-bit ARM Linux boards (ARMv7, hard float): Debian's
# g++-arm-linux-gnueabihf, tests under qemu-arm. Used by the `armhf` preset.
set(CMS_CROSS_TRIPLE arm-linux-gnueabihf)
set(CMS_CROSS_QEMU qemu-arm)
set(CMAKE_SYSTEM_PROCESSOR armv7l)
include(${CMAKE_CURRENT_LIST_DIR}/cross-common.cmake)
