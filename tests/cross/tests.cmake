# Cross builds only (labels integration, cross): the target's cms-ik, run under qemu-user, must
# reproduce the host's Section V run (q columns within 1e-9 rad) - tools/compare-cross.sh.
set(CMS_HOST_CMS_IK "${PROJECT_SOURCE_DIR}/build/release/firmware/cms-ik"
    CACHE FILEPATH "Host cms-ik whose paper-sec5 run the cross-built one is compared with")
# One word per argument for the script (the emulator is a CMake list: qemu, -L, sysroot).
string(REPLACE ";" " " _cms_emulator "${CMAKE_CROSSCOMPILING_EMULATOR}")
add_test(NAME cross_sec5_matches_host
         COMMAND ${PROJECT_SOURCE_DIR}/tools/compare-cross.sh
                 --host "${CMS_HOST_CMS_IK}"
                 --target "$<TARGET_FILE:cms-ik>"
                 --emulator "${_cms_emulator}"
                 --out "${CMAKE_CURRENT_BINARY_DIR}/cross-sec5")
set_tests_properties(cross_sec5_matches_host PROPERTIES LABELS "integration;cross")
