# Shared part of the Debian cross toolchains (included by the per-target files, which set
# CMS_CROSS_TRIPLE and CMS_CROSS_QEMU first). Tests run under qemu-user via the emulator.

set(CMAKE_SYSTEM_NAME Linux)
set(CMAKE_C_COMPILER ${CMS_CROSS_TRIPLE}-gcc)
set(CMAKE_CXX_COMPILER ${CMS_CROSS_TRIPLE}-g++)

# Libraries and headers come from the target's multiarch tree (libc6-dev-*-cross), programs
# (cmake, qemu, python) from the host.
set(CMAKE_FIND_ROOT_PATH /usr/${CMS_CROSS_TRIPLE})
set(CMAKE_FIND_ROOT_PATH_MODE_PROGRAM NEVER)
set(CMAKE_FIND_ROOT_PATH_MODE_LIBRARY ONLY)
set(CMAKE_FIND_ROOT_PATH_MODE_INCLUDE ONLY)
set(CMAKE_FIND_ROOT_PATH_MODE_PACKAGE ONLY)

# ctest (and doctest_discover_tests at build time) run target binaries through qemu-user;
# -L makes the target's dynamic loader and libc the ones qemu maps. The loader's own search
# path starts at /lib/<triple>, which is not under -L: qemu falls back to the host's, where
# Debian multiarch (libsodium-dev:<arch> pulls in libc6:<arch>) has a libc of another build
# than the cross loader; mixed, a forked child hung in abort(). LD_LIBRARY_PATH keeps the
# libraries with the loader they came with.
set(CMAKE_CROSSCOMPILING_EMULATOR ${CMS_CROSS_QEMU} -L /usr/${CMS_CROSS_TRIPLE}
    -E LD_LIBRARY_PATH=/usr/${CMS_CROSS_TRIPLE}/lib)

# Header-only dependencies are the host's Debian packages: they hold no target code. Their
# configs live outside the target root, so their directories are given explicitly. Eigen's
# config exports /usr/include/eigen3 (safe); doctest's and nlohmann_json's export /usr/include
# itself, which would put the host's libc headers ahead of the target's, so host-packages/
# wraps them with an include directory holding only their own header tree.
set(Eigen3_DIR /usr/share/eigen3/cmake CACHE PATH "Eigen3 config (host, header-only)")
set(doctest_DIR ${CMAKE_CURRENT_LIST_DIR}/host-packages CACHE PATH "doctest config wrapper (host, header-only)")
set(nlohmann_json_DIR ${CMAKE_CURRENT_LIST_DIR}/host-packages
    CACHE PATH "nlohmann_json config wrapper (host, header-only)")
# libsodium is compiled code, so unlike the above it must be the target's: Debian multiarch
# puts it in /usr/lib/<triple>, outside the find root; host-packages/ points there.
set(sodium_DIR ${CMAKE_CURRENT_LIST_DIR}/host-packages CACHE PATH "libsodium config wrapper (target multiarch library)")
