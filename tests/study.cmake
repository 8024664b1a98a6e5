# bubbly study (issue 6): sweeps through the command, the error against the reference and the
# exact release, failed points, resume, refusals; the MPI case runs where the build has MPI and
# exits with 77 (ctest: skipped) where it has none.
bubbly_add_test(test_study SOURCES test_study.cpp LIBS bubbly_framework nlohmann_json::nlohmann_json)
add_dependencies(test_study bubbly)
if(MPI_CXX_FOUND AND MPIEXEC_EXECUTABLE)
  target_compile_definitions(test_study PRIVATE BUBBLY_MPIEXEC="${MPIEXEC_EXECUTABLE}")
endif()
