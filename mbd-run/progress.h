/* mbd-run/progress.h — a progress bar on stderr for long runs, drawn only
 * when stderr is a terminal (isatty(2)); silent otherwise (pipes, files,
 * the test suite).
 *
 *   cli_progress p;
 *   cli_progress_init(&p, "simulating", 50);     total units (steps, points)
 *   cli_progress_update(&p, done);               redrawn only when it moves
 *   cli_progress_done(&p);                       ends the line
 */
#ifndef MBD_RUN_PROGRESS_H
#define MBD_RUN_PROGRESS_H

typedef struct cli_progress {
  int tty;             /* stderr is a terminal */
  double total;
  int last;            /* last drawn bar position (permille), -1 none */
  int shown;
  char label[48];
} cli_progress;

void cli_progress_init(cli_progress *p, const char *label, double total);
void cli_progress_update(cli_progress *p, double done);
void cli_progress_done(cli_progress *p);

/* The progress of a run whose work is shared by MPI ranks (mfpt, gsn): a
 * libmbd progress callback (ctx a cli_rank_bar) on each rank's share.  Rank
 * 0 draws (when on) base + its own count times the ranks; rank 0's SIGINT
 * (cli_interrupted) is sent to the other ranks, which set theirs when told
 * (mpi.h).  Returns 1 (stop) once cli_interrupted is set. */
typedef struct cli_rank_bar {
  cli_progress p;
  int on;
  double base;   /* the work of the phases before */
  int ranks;     /* rank 0 sees its own share: about 1/ranks of the work */
} cli_rank_bar;
int cli_rank_bar_show(void *ctx, long done, long total);

#endif
