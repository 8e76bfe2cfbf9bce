/* mbd-run/progress.c — the progress bar (see progress.h). */
#include "mbd-run/progress.h"

#include <math.h>
#include <stdio.h>
#include <string.h>
#include <unistd.h>

#include "mbd-run/cli.h"
#include "mbd-run/mpi.h"

#define BAR 40

void cli_progress_init(cli_progress *p, const char *label, double total)
{
  memset(p, 0, sizeof *p);
  p->tty = isatty(2);
  p->total = total > 0 ? total : 1;
  p->last = -1;
  snprintf(p->label, sizeof p->label, "%s", label ? label : "");
}

void cli_progress_update(cli_progress *p, double done)
{
  if (!p || !p->tty) return;
  double f = done / p->total;
  if (!(f >= 0)) f = 0;
  if (f > 1) f = 1;
  int pm = (int)(f * 1000);
  if (pm == p->last) return;
  p->last = pm;
  int k = (int)(f * BAR);
  fprintf(stderr, "\r%s [%.*s%*s] %3d%%", p->label, k, "########################################",
          BAR - k, "", pm / 10);
  fflush(stderr);
  p->shown = 1;
}

void cli_progress_done(cli_progress *p)
{
  if (!p || !p->tty || !p->shown) return;
  cli_progress_update(p, p->total);
  fputc('\n', stderr);
  p->shown = 0;
}

int cli_rank_bar_show(void *ctx, long done, long total)
{
  cli_rank_bar *b = ctx;
  if (b->on) cli_progress_update(&b->p, b->base + fmin((double)done * b->ranks, (double)total));
  if (b->ranks > 1) {   /* rank 0's SIGINT: it tells the others, they stop when told */
    if (cli_interrupted) mbdmpi_cancel_send();
    else if (mbdmpi_cancel_poll()) cli_interrupted = 1;
  }
  return cli_interrupted ? 1 : 0;
}
