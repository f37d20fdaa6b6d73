# doctest for cross builds: Debian's doctest-dev headers and CMake module, with an include
# directory that holds only doctest/ (Debian's own config exports the whole /usr/include).
include("${CMAKE_CURRENT_LIST_DIR}/cms_host_header_tree.cmake")
if(NOT TARGET doctest::doctest)
  cms_host_header_tree(doctest _cms_doctest_inc)
  add_library(doctest::doctest INTERFACE IMPORTED)
  set_target_properties(doctest::doctest PROPERTIES
    INTERFACE_COMPILE_FEATURES cxx_std_11
    INTERFACE_INCLUDE_DIRECTORIES "${_cms_doctest_inc}")
  # doctest.cmake (doctest_discover_tests) is Debian's, unchanged: it runs the test binaries
  # through the target's CROSSCOMPILING_EMULATOR.
  list(APPEND CMAKE_MODULE_PATH /usr/lib/cmake/doctest)
endif()
