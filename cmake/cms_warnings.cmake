# Warning flags for project code (third-party headers are included as SYSTEM).
# cms_set_warnings(target) applies them; CMS_WERROR makes them fatal.
function(cms_set_warnings target)
  target_compile_options(${target} PRIVATE
    -Wall -Wextra -Wpedantic -Wshadow -Wconversion -Wsign-conversion
    -Wdouble-promotion -Wnon-virtual-dtor -Wold-style-cast -Wcast-align
    -Wnull-dereference -Wimplicit-fallthrough)
  if(CMS_WERROR)
    target_compile_options(${target} PRIVATE -Werror)
  endif()
endfunction()
