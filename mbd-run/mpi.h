/* mbd-run/mpi.h — the optional MPI layer of mbd-run (./configure --with-mpi;
 * compiled only then, with MBD_HAVE_MPI defined; without it the commands get
 * the one-rank stubs at the end of this file).  Every MPI call of the
 * program lives in mpi.c.
 *
 * MPI is started only when the process was launched by an MPI launcher
 * (mpirun/mpiexec: OMPI_COMM_WORLD_SIZE, PMIX_RANK or PMI_SIZE in the
 * environment); a plain `mbd-run basin ...` of an MPI build runs exactly as
 * the serial program and never touches MPI.
 *
 * The basin is distributed by cells: rank r of size computes the cells
 * k = j·nx + i with k % size == r (OpenMP threads within each rank, as
 * before), and the cells are gathered to rank 0, which alone prints, shows
 * the progress bar (all ranks' cells) and writes the CSV.  Every cell is
 * deterministic, so the file equals the serial one byte for byte.  SIGINT is
 * handled by rank 0 (the other ranks ignore it): it sends a cancel to the
 * others, every rank finishes the cells it is computing, the partial result
 * is gathered and written as in the serial program (exit 130).
 *
 * A sweep (natural continuation) is distributed by the points of each block
 * (mbd_sweep_opts.block): point j of a block is solved by rank j % size and
 * broadcast from it after the block (mbdmpi_sweep_share), so every rank
 * follows the same branch and rank 0 prints and writes.  Rank 0's SIGINT
 * flag travels with the same broadcast: every rank stops after that block.
 *
 * The MFPT (mbd-run mfpt) is distributed by the units of libmbd's
 * mbd_mfpt_dist (mfpt.h): Monte Carlo block u of 64 walkers and chain state
 * u on rank u % size; mbdmpi_mfpt_share gathers every rank's units to every
 * rank (MPI_Allgatherv of bytes), which then sums them in unit order (the
 * serial sums, the serial bytes) and runs the chain's iterations itself.
 * Rank 0 prints and writes.  Rank 0's SIGINT stops its own units and is
 * sent to the others (mbdmpi_cancel_send, from its progress callback), which
 * look for it in theirs (mbdmpi_cancel_poll) and stop too; the phase is then
 * incomplete on every rank (rank 0's units not done) and all stop at the
 * exchange.  Without MPI_THREAD_SERIALIZED the others see it only there.
 *
 * A gsn parameter study (cmd_gsn.c) finds its fixed points on rank 0 and
 * broadcasts them; value i's GSN and bisections run on rank i % size
 * (mbd_robust_opts.part), and mbdmpi_mfpt_share (units of one value)
 * gathers the values to every rank.  Its SIGINT travels as mfpt's. */
#ifndef MBD_RUN_MPI_H
#define MBD_RUN_MPI_H

#include <signal.h>

#include "libmbd/gait/basin.h"
#include "libmbd/gait/mfpt.h"

#ifdef MBD_HAVE_MPI
/* Start MPI if launched by an MPI launcher.  Returns the number of ranks
 * (1: not under MPI, or a single rank), or −1 (with a message) on failure. */
int mbdmpi_start(void);
int mbdmpi_rank(void);   /* 0 when not under MPI */
int mbdmpi_size(void);   /* 1 when not under MPI */
/* Finalize MPI if it was started (idempotent). */
void mbdmpi_stop(void);

/* Collective: 1 if ok is non-zero on every rank, else 0. */
int mbdmpi_all_ok(int ok);
/* Collective: broadcast n doubles / n ints from rank 0. */
int mbdmpi_bcast_doubles(double *x, int n);
int mbdmpi_bcast_ints(int *x, long n);
/* Collective: broadcast the cells (nx·ny) from rank 0 (e.g. after --resume). */
int mbdmpi_bcast_cells(mbd_basin_cell *cells, long n);

/* Collective: broadcast n bytes from rank 0. */
int mbdmpi_bcast_bytes(void *x, size_t n);

/* An mbd_sweep_share for mbd_gait_sweep_run (ctx: rank 0's SIGINT flag, a
 * volatile sig_atomic_t *): collective over the ranks. */
int mbdmpi_sweep_share(void *ctx, mbd_sweep_point *pts, int i0, int cnt);

/* An mbd_mfpt_share (mfpt.h; ctx unused): collective.  First the ranks
 * agree (items NULL: this rank failed; then it fails on every rank), then
 * every rank's items go to every rank. */
int mbdmpi_mfpt_share(void *ctx, void *items, size_t item_size, long n, long group);
/* Rank 0: tell every other rank to stop (once; nothing on other ranks). */
void mbdmpi_cancel_send(void);
/* Ranks > 0: 1 once rank 0 said stop (0 on rank 0). */
int mbdmpi_cancel_poll(void);
/* Collective, once the ranks agreed to end: a stop sent and not yet looked
 * for is received, so that no message is left over. */
void mbdmpi_cancel_drain(void);

/* Collective: mbd_basin distributed over the ranks (same arguments).  The
 * cells on entry must be the same on every rank (mbdmpi_bcast_cells).  On
 * rank 0 the cells on return are the complete result and *n_done counts the
 * cells computed or kept on all ranks; progress is called on rank 0 only,
 * with the totals of all ranks; cancel is looked at on rank 0 only (other
 * ranks are told).  On other ranks the cells on return hold their own part.
 * An error on any rank is an error on every rank. */
int mbdmpi_basin(const mbd_model *m, const mbd_gait_opts *o, const double *p, const double *vstar,
                 const mbd_basin_spec *s, mbd_basin_cell *cells, mbd_basin_progress progress,
                 void *ctx, volatile sig_atomic_t *cancel, long *n_done, mbd_err *err);

#else
/* the serial program (configured without MPI): no MPI at all, one rank */
#define mbdmpi_start() 1
#define mbdmpi_rank() 0
#define mbdmpi_size() 1
#define mbdmpi_stop() ((void)0)
#define mbdmpi_all_ok(ok) (ok)
#define mbdmpi_bcast_doubles(x, n) 0
#define mbdmpi_bcast_ints(x, n) 0
#define mbdmpi_bcast_cells(c, n) 0
#define mbdmpi_bcast_bytes(x, n) 0
#define mbdmpi_sweep_share NULL
#define mbdmpi_mfpt_share NULL
#define mbdmpi_cancel_send() ((void)0)
#define mbdmpi_cancel_poll() 0
#define mbdmpi_cancel_drain() ((void)0)
#define mbdmpi_basin mbd_basin
#endif

#endif
