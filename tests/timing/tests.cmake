# Timing tests (label timing, in the default run): bounded work of the IK cycle, by counts.
# The test compiles its own core copy with CMS_CORE_WORK_COUNTERS (the shipped core has no counters).
get_target_property(_cms_timing_core_dir cms_core SOURCE_DIR)
get_target_property(_cms_timing_core_srcs cms_core SOURCES)
list(TRANSFORM _cms_timing_core_srcs PREPEND "${_cms_timing_core_dir}/")
cms_add_test(NAME test_bounded_work LABEL timing
             SOURCES timing/test_bounded_work.cpp ${_cms_timing_core_srcs})
target_compile_definitions(test_bounded_work PRIVATE CMS_CORE_WORK_COUNTERS)
