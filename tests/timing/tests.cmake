# Timing tests (label timing, in the default run): bounded work of the IK cycle, by counts.
# The test compiles its own core copy with CMS_CORE_WORK_COUNTERS (the shipped core has no counters).
cms_core_source_paths(_cms_timing_core_srcs)
cms_add_test(NAME test_bounded_work LABEL timing
             SOURCES timing/test_bounded_work.cpp support/work_counters.cpp ${_cms_timing_core_srcs})
target_compile_definitions(test_bounded_work PRIVATE CMS_CORE_WORK_COUNTERS)
