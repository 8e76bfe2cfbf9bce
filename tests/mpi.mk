# tests/mpi.mk — mbd-run basin over MPI (./configure --with-mpi); the script
# skips itself when mbd-run was built without MPI.
dist_check_SCRIPTS += tests/cli/mpi.sh
