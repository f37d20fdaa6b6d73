# Benchmarks and the WCET run (not part of the test run): cms_bench (Google Benchmark: SVD, IK
# cycle, KDL) and cms_wcet. Off by default; tools/bench.sh builds them with -DCMS_BUILD_BENCH=ON.
option(CMS_BUILD_BENCH "Build bench/ (needs libbenchmark-dev and liborocos-kdl-dev)" OFF)
if(NOT CMS_BUILD_BENCH)
  return()
endif()

find_package(benchmark REQUIRED)
find_package(orocos_kdl REQUIRED)

add_library(cms_bench_data STATIC bench_data.cpp)
target_include_directories(cms_bench_data PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(cms_bench_data PUBLIC cms::core)
cms_set_warnings(cms_bench_data)

add_executable(cms_bench bench_main.cpp bench_svd.cpp bench_ik_cycle.cpp bench_kdl.cpp)
target_include_directories(cms_bench PRIVATE ${orocos_kdl_INCLUDE_DIRS})
target_link_libraries(cms_bench PRIVATE cms_bench_data benchmark::benchmark ${orocos_kdl_LIBRARIES})
cms_set_warnings(cms_bench)

# The WCET run: the timing test's adversarial inputs (tests/support), timed one cycle at a time.
add_executable(cms_wcet wcet.cpp)
target_include_directories(cms_wcet PRIVATE ${PROJECT_SOURCE_DIR}/tests/support)
target_link_libraries(cms_wcet PRIVATE cms::core)
cms_set_warnings(cms_wcet)

if(CMS_BUILD_TESTS)
  # The self-checks the timings rest on (KDL chain = our Jacobian, SVD accuracy), without timing.
  enable_testing()  # the top level enables it only after this directory
  add_test(NAME bench_self_check COMMAND cms_bench --self-check)
  set_tests_properties(bench_self_check PROPERTIES LABELS bench)
endif()
