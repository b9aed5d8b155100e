# cmake -DNM=<nm> -DFILES="a;b" -P check_control_symbols.cmake
# Fails if any of FILES (the bipedpbc::control archive, a firmware image) references or holds an
# exception, RTTI, heap, iostream, JSON or SUNDIALS symbol: the embedded core's promise, checked on
# what the linker sees rather than on the source.
# Parts of a demangled name; the C allocator's functions are matched as whole names (a sanitizer's
# __asan_stack_malloc_N is not the heap).
set(_allocators " (malloc|calloc|realloc|aligned_alloc|posix_memalign)$")
set(_forbidden
  "__cxa_throw" "__cxa_allocate_exception" "__cxa_begin_catch" "__gxx_personality"
  "operator new" "operator delete" "typeinfo"
  "std::ios_base" "std::basic_ostream" "std::__cxx11::basic_string" "nlohmann" "CVode" "N_V" "SUNContext")
foreach(_file IN LISTS FILES)
  execute_process(COMMAND ${NM} -C ${_file} RESULT_VARIABLE _rc OUTPUT_VARIABLE _symbols ERROR_VARIABLE _err)
  if(NOT _rc EQUAL 0)
    message(FATAL_ERROR "${NM} ${_file} failed: ${_err}")
  endif()
  string(REPLACE "\n" ";" _lines "${_symbols}")
  set(_bad "")
  foreach(_line IN LISTS _lines)
    if(_line MATCHES "${_allocators}")
      list(APPEND _bad "${_line}")
    endif()
    foreach(_word IN LISTS _forbidden)
      string(FIND "${_line}" "${_word}" _at)
      if(NOT _at EQUAL -1)
        list(APPEND _bad "${_line}")
      endif()
    endforeach()
  endforeach()
  if(_bad)
    list(REMOVE_DUPLICATES _bad)
    string(REPLACE ";" "\n  " _bad "${_bad}")
    message(FATAL_ERROR "${_file} has symbols the embedded core must not have:\n  ${_bad}")
  endif()
  list(LENGTH _lines _n)
  message(STATUS "${_file}: ${_n} symbols, no allocator and none of: ${_forbidden}")
endforeach()
