# libsodium for cross builds: the target's own library from Debian multiarch
# (libsodium-dev:arm64 / :armhf in /usr/lib/<triple>), headers through a tree of their own.
include("${CMAKE_CURRENT_LIST_DIR}/cms_host_header_tree.cmake")
if(NOT TARGET sodium::sodium)
  # The static archive: then neither the board nor qemu-user (whose -L root is
  # /usr/<triple>, not /usr/lib/<triple>) has to find libsodium.so at run time.
  set(_cms_sodium_lib "/usr/lib/${CMS_CROSS_TRIPLE}/libsodium.a")
  if(NOT CMS_CROSS_TRIPLE OR NOT EXISTS "${_cms_sodium_lib}" OR NOT EXISTS /usr/include/sodium.h)
    set(sodium_FOUND FALSE)
    set(sodium_NOT_FOUND_MESSAGE
        "no ${_cms_sodium_lib}: install the target's libsodium-dev (tools/setup-deps.sh, Debian multiarch)")
    return()
  endif()
  # Multi-Arch: same, so the headers are one copy for every architecture.
  cms_host_header_tree(sodium _cms_sodium_inc)
  if(NOT EXISTS "${_cms_sodium_inc}/sodium.h")
    file(CREATE_LINK /usr/include/sodium.h "${_cms_sodium_inc}/sodium.h" SYMBOLIC)
  endif()
  add_library(sodium::sodium STATIC IMPORTED)
  set_target_properties(sodium::sodium PROPERTIES
    IMPORTED_LOCATION "${_cms_sodium_lib}"
    INTERFACE_INCLUDE_DIRECTORIES "${_cms_sodium_inc}")
endif()
set(sodium_FOUND TRUE)
