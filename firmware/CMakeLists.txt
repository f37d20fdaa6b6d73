# firmware: the cms-ik executable and the host-side library behind it
# (CLI, scenarios, reference files, run log and summary, offline simulator).
add_library(cms_app STATIC
  src/number_text.cpp
  src/reference_csv.cpp
  src/scenarios.cpp
  src/run_log.cpp
  src/run_summary.cpp
  src/simulate.cpp
  src/simulate_command.cpp
  src/cli.cpp)
target_include_directories(cms_app PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_link_libraries(cms_app PUBLIC cms::core)
target_compile_definitions(cms_app PRIVATE CMS_IK_VERSION="${PROJECT_VERSION}")
cms_set_warnings(cms_app)

add_executable(cms-ik src/main.cpp)
target_link_libraries(cms-ik PRIVATE cms_app)
cms_set_warnings(cms-ik)
