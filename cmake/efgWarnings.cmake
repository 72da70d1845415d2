# efg_strict(<target>): warnings (errors with EFG_WERROR) and sanitizers for efg's own targets.
# Never applied to efg::efg itself, so consumers keep their own flags.
function(efg_strict target)
  target_compile_options(${target} PRIVATE -Wall -Wextra -Wpedantic $<$<BOOL:${EFG_WERROR}>:-Werror>)
  if(EFG_SANITIZE)
    target_compile_options(${target} PRIVATE -fsanitize=${EFG_SANITIZE} -fno-omit-frame-pointer
                                             -fno-sanitize-recover=all)
    target_link_options(${target} PRIVATE -fsanitize=${EFG_SANITIZE})
  endif()
endfunction()
