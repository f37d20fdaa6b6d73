# Tests of the HAL backends (label: unit); included from tests/CMakeLists.txt,
# so source paths are relative to tests/.
cms_add_test(NAME test_sim_drive LABEL unit SOURCES hal/test_sim_drive.cpp LIBS cms::hal)
