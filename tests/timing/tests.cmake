# Timing tests (label timing, in the default run): bounded work of the IK cycle, by counts, on
# the core copy that counts (cms_core_counted, tests/CMakeLists.txt; the shipped core has no counters).
cms_add_test(NAME test_bounded_work LABEL timing SOURCES timing/test_bounded_work.cpp LIBS cms_core_counted)
