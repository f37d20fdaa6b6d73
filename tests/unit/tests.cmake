# Unit tests of the core (label: unit).
cms_add_test(NAME test_ik_step LABEL unit SOURCES unit/test_ik_step.cpp)
