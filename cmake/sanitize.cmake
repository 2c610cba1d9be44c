# STRATA_SANITIZE: compiler sanitizers for strata's own targets (the library, the CLI, the tests,
# the benchmarks and examples), e.g. -DSTRATA_SANITIZE=address,undefined. Included from the top
# level before any target, so every target of this project gets the flags and none of the
# prebuilt dependencies does. Debian's libraries (PoCL, LLVM, Assimp, OpenImageIO, Embree) stay
# uninstrumented: ASan still sees their heap through its malloc, which is why
# tests/sanitizers/lsan.supp names their allocations. scripts/sanitize builds and runs it.
if(STRATA_SANITIZE)
  string(REPLACE "," ";" _strata_sanitizers "${STRATA_SANITIZE}")
  foreach(s IN LISTS _strata_sanitizers)
    if(NOT s MATCHES "^(address|undefined|leak|thread)$")
      message(FATAL_ERROR "STRATA_SANITIZE: unknown sanitizer '${s}' (address, undefined, leak, thread)")
    endif()
  endforeach()
  if("address" IN_LIST _strata_sanitizers AND "thread" IN_LIST _strata_sanitizers)
    message(FATAL_ERROR "STRATA_SANITIZE: address and thread cannot be combined")
  endif()
  set(STRATA_SANITIZE_FLAGS -fsanitize=${STRATA_SANITIZE} -fno-omit-frame-pointer)
  if("undefined" IN_LIST _strata_sanitizers)
    # an undefined-behaviour report fails the run instead of scrolling by
    list(APPEND STRATA_SANITIZE_FLAGS -fno-sanitize-recover=undefined)
  endif()
  add_compile_options(${STRATA_SANITIZE_FLAGS})
  add_link_options(${STRATA_SANITIZE_FLAGS})
  message(STATUS "strata: sanitizers ${STRATA_SANITIZE} on strata's targets")
endif()
