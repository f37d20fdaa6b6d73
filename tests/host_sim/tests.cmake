# Tests of cms-host-sim (label: unit): SimRobot on the in-process loopback bus (no CAN
# needed), the DBC file against the protocol, and the executable's command line.
cms_add_test(NAME test_host_sim LABEL unit
  SOURCES host_sim/test_sim_robot.cpp host_sim/test_fault_injection.cpp host_sim/test_host_sim_cli.cpp
  LIBS cms::host_sim)
cms_add_test(NAME test_host_sim_dbc LABEL unit SOURCES host_sim/test_dbc.cpp LIBS cms::hal)
if(TARGET cms-host-sim)
  # Starts the executable by a shell command: host builds only.
  cms_add_test(NAME test_host_sim_exe LABEL unit SOURCES host_sim/test_host_sim_exe.cpp RUNS cms-host-sim)
endif()
