# Many runs (issue 21): sweep plans and their statistics, and the pools that spread runs over
# worker processes or MPI ranks. What a run is, is the caller's (tools wires the navigation).
mrnav_module(runs
  SOURCES sweep_plan.cpp sweep_statistics.cpp process_pool.cpp mpi_pool.cpp
  LINKS PUBLIC mrnav::core PRIVATE MPI::MPI_C Threads::Threads)
# The C API only: mpi.h would otherwise pull in Open MPI's deprecated C++ bindings.
target_compile_definitions(mrnav_runs PRIVATE OMPI_SKIP_MPICXX MPICH_SKIP_MPICXX)
