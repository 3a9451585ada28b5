add_executable(sph_tests
  main.cpp
  test_kernel.cpp
  test_grid.cpp
  test_density.cpp
  test_conservation.cpp
  test_solver.cpp
  test_stability.cpp
  test_extreme.cpp
  test_3d.cpp
  test_bodies.cpp
  test_dfsph.cpp
  test_parameters.cpp)
target_link_libraries(sph_tests PRIVATE sph_core sph_warnings)

# One CTest entry per group, so that ctest names what failed.
foreach(group kernel grid density conservation solver stability extreme 3d bodies dfsph parameters)
  add_test(NAME cpp.${group} COMMAND sph_tests ${group})
endforeach()
