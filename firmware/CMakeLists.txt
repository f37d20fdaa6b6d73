# firmware: the cms-ik executable and the host-side library behind it
# (CLI, scenarios, reference files, run log and summary, offline simulator).
add_library(cms_app STATIC
  src/placeholder.cpp)
target_include_directories(cms_app PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_link_libraries(cms_app PUBLIC cms::core)
cms_set_warnings(cms_app)

add_executable(cms-ik src/main.cpp)
target_link_libraries(cms-ik PRIVATE cms_app)
cms_set_warnings(cms-ik)
