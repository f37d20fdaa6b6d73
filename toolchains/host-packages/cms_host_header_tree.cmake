# Helper of the cross config wrappers: exposes one host header tree (/usr/include/<name>) in a
# directory of its own, so that the target's include path never contains the host's /usr/include.
function(cms_host_header_tree name out_var)
  set(dir "${CMAKE_BINARY_DIR}/host-headers/${name}")
  if(NOT EXISTS "${dir}/${name}")
    file(MAKE_DIRECTORY "${dir}")
    file(CREATE_LINK "/usr/include/${name}" "${dir}/${name}" SYMBOLIC)
  endif()
  set(${out_var} "${dir}" PARENT_SCOPE)
endfunction()
