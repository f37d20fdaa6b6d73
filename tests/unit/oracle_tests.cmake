# Oracle tests of the core's numerics (label: unit): SVD and damped inverse
# against Eigen, kinematics against finite differences and the design check values.
cms_add_test(NAME test_jacobi_svd LABEL unit SOURCES unit/test_jacobi_svd.cpp)
cms_add_test(NAME test_damped_inverse LABEL unit SOURCES unit/test_damped_inverse.cpp)
cms_add_test(NAME test_kinematics LABEL unit SOURCES unit/test_kinematics.cpp)
