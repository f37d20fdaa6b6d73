# Unit tests of the core (label: unit).
cms_add_test(NAME test_ik_step LABEL unit SOURCES unit/test_ik_step.cpp)
add_test(NAME core_hygiene COMMAND ${PROJECT_SOURCE_DIR}/tools/check-core-hygiene.sh ${PROJECT_SOURCE_DIR}/core)
set_tests_properties(core_hygiene PROPERTIES LABELS unit)
