# nlohmann_json for cross builds: Debian's nlohmann-json3-dev headers, with an include
# directory that holds only nlohmann/ (Debian's own config exports the whole /usr/include).
include("${CMAKE_CURRENT_LIST_DIR}/cms_host_header_tree.cmake")
if(NOT TARGET nlohmann_json::nlohmann_json)
  cms_host_header_tree(nlohmann _cms_json_inc)
  add_library(nlohmann_json::nlohmann_json INTERFACE IMPORTED)
  set_target_properties(nlohmann_json::nlohmann_json PROPERTIES
    INTERFACE_COMPILE_FEATURES cxx_std_11
    INTERFACE_INCLUDE_DIRECTORIES "${_cms_json_inc}")
endif()
