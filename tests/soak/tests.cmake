# The soak (tests/soak/cms_soak.cpp): the real loop on SimDrive and FakeClock over random references.
# soak_short (label integration, every run incl. asan: 1e5 cycles = 20 min simulated, ~35 s
# under ASan on the loaded 2-core machine) and soak_full (label soak).
# Its own core copy with CMS_CORE_WORK_COUNTERS (per-cycle work bounds), as tests/timing does; the core's
# objects are linked directly, so they take precedence over the libcms_core.a behind cms_app.
cms_core_source_paths(_cms_soak_core_srcs)
add_executable(cms_soak ${CMAKE_CURRENT_LIST_DIR}/cms_soak.cpp ${CMAKE_CURRENT_LIST_DIR}/../support/alloc_counter.cpp
               ${CMAKE_CURRENT_LIST_DIR}/../support/work_counters.cpp ${_cms_soak_core_srcs})
target_include_directories(cms_soak PRIVATE ${CMAKE_CURRENT_LIST_DIR} ${CMAKE_CURRENT_LIST_DIR}/../support)
target_link_libraries(cms_soak PRIVATE cms_app)
target_compile_definitions(cms_soak PRIVATE CMS_CORE_WORK_COUNTERS)
cms_set_warnings(cms_soak)

if(CMAKE_CROSSCOMPILING)
  return()  # built for the target; 1e7 cycles under qemu-user is not a CI job
endif()
add_test(NAME soak_short COMMAND cms_soak --cycles 100000 --seed 1 --json ${CMAKE_CURRENT_BINARY_DIR}/soak_short.json)
set_tests_properties(soak_short PROPERTIES LABELS integration TIMEOUT 300)
add_test(NAME soak_full COMMAND cms_soak --cycles 10000000 --seed 1 --json ${CMAKE_CURRENT_BINARY_DIR}/soak_full.json)
set_tests_properties(soak_full PROPERTIES LABELS soak TIMEOUT 7200)
