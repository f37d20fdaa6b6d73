# Tests of the live reference stream: wire format and receiver rules (label unit),
# UdpReference over loopback UDP and tools/send_reference.py (label integration).
cms_add_test(NAME test_reference_datagram LABEL unit SOURCES unit/test_reference_datagram.cpp)
cms_add_test(NAME test_stream_filter LABEL unit SOURCES unit/test_stream_filter.cpp support/alloc_counter.cpp
             LIBS cms_app)
find_package(Threads REQUIRED)
# alloc_counter.cpp replaces the global allocator: this executable only.
cms_add_test(NAME test_udp_reference LABEL integration
             SOURCES integration/test_udp_reference.cpp support/alloc_counter.cpp LIBS cms_app Threads::Threads
             HOST_ONLY)
# End to end: the real cms-ik run --udp fed by the Python sender (about 3 s).
cms_add_test(NAME test_udp_run LABEL integration SOURCES integration/test_udp_run.cpp LIBS cms_app RUNS cms-ik)
