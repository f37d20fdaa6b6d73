# Test executables: one per unit, doctest cases discovered into ctest with labels.
# Labels: unit, integration (default run); timing; bench and soak (excluded by default).
find_package(doctest REQUIRED)
include(doctest)

add_library(cms_test_main STATIC support/doctest_main.cpp)
target_link_libraries(cms_test_main PUBLIC doctest::doctest)

# cms_add_test(NAME <exe> LABEL <label> SOURCES <files...> [LIBS <libs...>])
function(cms_add_test)
  cmake_parse_arguments(T "" "NAME;LABEL" "SOURCES;LIBS" ${ARGN})
  add_executable(${T_NAME} ${T_SOURCES})
  target_link_libraries(${T_NAME} PRIVATE cms::core cms_test_main ${T_LIBS})
  target_include_directories(${T_NAME} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/support)
  target_compile_definitions(${T_NAME} PRIVATE CMS_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
                                               CMS_BINARY_DIR="${PROJECT_BINARY_DIR}")
  cms_set_warnings(${T_NAME})
  doctest_discover_tests(${T_NAME} TEST_PREFIX "${T_NAME}:" PROPERTIES LABELS ${T_LABEL})
endfunction()

include(${CMAKE_CURRENT_SOURCE_DIR}/unit/tests.cmake)
include(${CMAKE_CURRENT_SOURCE_DIR}/unit/oracle_tests.cmake OPTIONAL)
include(${CMAKE_CURRENT_SOURCE_DIR}/unit/alloc_property_tests.cmake OPTIONAL)
include(${CMAKE_CURRENT_SOURCE_DIR}/integration/tests.cmake OPTIONAL)
include(${CMAKE_CURRENT_SOURCE_DIR}/hal/tests.cmake OPTIONAL)
