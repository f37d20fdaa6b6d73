# Unit tests of the core (label: unit).
cms_add_test(NAME test_ik_step LABEL unit SOURCES unit/test_ik_step.cpp)
# A grep over the sources with host tools: the host build runs it, a cross build has nothing to add.
if(NOT CMAKE_CROSSCOMPILING)
  add_test(NAME core_hygiene COMMAND ${PROJECT_SOURCE_DIR}/tools/check-core-hygiene.sh ${PROJECT_SOURCE_DIR}/core)
  set_tests_properties(core_hygiene PROPERTIES LABELS unit)
endif()
cms_add_test(NAME test_platform LABEL unit SOURCES unit/test_platform.cpp)
cms_add_test(NAME test_ik_controller LABEL unit SOURCES unit/test_ik_controller.cpp LIBS cms::hal)
