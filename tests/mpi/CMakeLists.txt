# The MPI tests (docs/scale-out.md): only in a build with MPI and an mpiexec to start ranks. Each
# starts 2 ranks with --oversubscribe, so they run on any machine, and all of them stay tiny.
# A build without MPI that finds itself one of several ranks (a launcher's variables) says so
# in one line and exits with 1, instead of running the same job K times.
if(NOT PREFMARL_WITH_MPI)
  add_test(NAME MpiAbsentRefusesToRunAsOneOfSeveralRanks
           COMMAND sh -c "out=$(OMPI_COMM_WORLD_SIZE=2 \"$1\" plugins 2>&1); code=$?; echo \"$out\"; test $code -eq 1 && test \"$out\" = \"$2\""
                   sh $<TARGET_FILE:prefmarl_cli>
                   "prefmarl: error: started as one of 2 processes (OMPI_COMM_WORLD_SIZE=2) but this prefmarl was built without MPI; rebuild it with Open MPI (libopenmpi-dev, -DPREFMARL_WITH_MPI=ON) or run it without mpirun")
  return()
endif()
if(NOT MPIEXEC_EXECUTABLE)
  return()
endif()
# mpiexec as root (CI runs as root) needs Open MPI's consent, given here and not globally.
set(PREFMARL_MPIEXEC_COMMAND env OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1 "${MPIEXEC_EXECUTABLE}"
    --oversubscribe)

# Ranks of one program: every rank runs the same tests and compares with the others.
prefmarl_add_test(test_mpi_ranks SOURCES mpi_ranks_test.cpp NO_DISCOVER)
add_test(NAME MpiRanks COMMAND ${PREFMARL_MPIEXEC_COMMAND} -n 2 $<TARGET_FILE:test_mpi_ranks>)
set_tests_properties(MpiRanks PROPERTIES TIMEOUT 120)

# The CLI under mpiexec: training, resume, learning, sweeps.
prefmarl_add_test(test_mpi_cli SOURCES mpi_cli_test.cpp)
list(JOIN PREFMARL_MPIEXEC_COMMAND " " mpiexec_line)
target_compile_definitions(test_mpi_cli PRIVATE PREFMARL_MPIEXEC="${mpiexec_line}")
