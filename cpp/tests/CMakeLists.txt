# Every test_*.cpp here is compiled into sph_tests, and every group of cases
# in them is registered with CTest, both read from the files themselves: a
# new file or a new group runs without an edit here (CONFIGURE_DEPENDS
# re-reads the directory at build time). A case's group is its name up to the
# first '/': TEST("kernel/...") is in group kernel, run as `sph_tests kernel/`.
file(GLOB _sph_test_sources CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/test_*.cpp")
list(SORT _sph_test_sources)
add_executable(sph_tests main.cpp ${_sph_test_sources})
target_link_libraries(sph_tests PRIVATE sph_core sph_warnings)

set(_sph_test_groups "")
foreach(_source IN LISTS _sph_test_sources)
  file(STRINGS "${_source}" _cases REGEX "^TEST\\(\"[^\"]+\"\\)")
  foreach(_case IN LISTS _cases)
    # "group/name" -> "group/"; a name without '/' is a group of its own
    string(REGEX REPLACE "^TEST\\(\"([^\"/]+/?).*$" "\\1" _group "${_case}")
    list(APPEND _sph_test_groups "${_group}")
  endforeach()
endforeach()
list(REMOVE_DUPLICATES _sph_test_groups)
if(NOT _sph_test_groups)
  message(FATAL_ERROR "cpp/tests: no TEST(\"group/name\") case in ${CMAKE_CURRENT_SOURCE_DIR}/test_*.cpp")
endif()

# One CTest entry per group, so that ctest names what failed; the trailing
# '/' keeps one group from also running another whose name it begins.
foreach(_group IN LISTS _sph_test_groups)
  string(REGEX REPLACE "/$" "" _name "${_group}")
  add_test(NAME cpp.${_name} COMMAND sph_tests "${_group}")
endforeach()
