# Version of the wrapped nlohmann_json: that of Debian's nlohmann-json3-dev (header-only).
include(/usr/share/cmake/nlohmann_json/nlohmann_jsonConfigVersion.cmake)
