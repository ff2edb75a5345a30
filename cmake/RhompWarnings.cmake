# rhomp_set_warnings(target): the warning level every rhomp target compiles with.
function(rhomp_set_warnings target)
  target_compile_options(${target} PRIVATE -Wall -Wextra -Wpedantic -Wno-unused-parameter)
endfunction()
