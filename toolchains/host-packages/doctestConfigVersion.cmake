# Version of the wrapped doctest: that of Debian's doctest-dev (header-only, no 32/64-bit check).
include(/usr/lib/cmake/doctest/doctestConfigVersion.cmake)
