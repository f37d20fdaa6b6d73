# Cross toolchain for 64-bit ARM Linux boards: Debian's g++-aarch64-linux-gnu, tests under
# qemu-aarch64. Used by the `aarch64` preset (cmake --preset aarch64).
set(CMS_CROSS_TRIPLE aarch64-linux-gnu)
set(CMS_CROSS_QEMU qemu-aarch64)
set(CMAKE_SYSTEM_PROCESSOR aarch64)
include(${CMAKE_CURRENT_LIST_DIR}/cross-common.cmake)
