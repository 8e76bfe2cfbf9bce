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

#endif
