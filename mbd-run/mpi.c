/* mbd-run/mpi.c — the optional MPI layer (see mpi.h).  Compiled only with
 * ./configure --with-mpi.
 *
 * The distributed basin, mbdmpi_basin:
 *  - every rank marks the cells it does not own (k % size != rank) as done
 *    and runs mbd_basin (OpenMP inside), so it computes only its own cells;
 *  - ranks > 0 report their progress to rank 0 (TAG_PROGRESS: own cells
 *    done, finished flag, whether a cancel was received) after every cell
 *    and poll for a cancel from rank 0 (TAG_CANCEL);
 *  - rank 0 shows the total, forwards its SIGINT as a cancel, and after its
 *    own cells waits for every rank's final report (a cancel sent but not
 *    yet received is then received by the rank, so no message is left
 *    over), then the ranks agree on errors and the own cells are gathered
 *    (MPI_Gatherv of 5 ints per cell) and put back in place on rank 0.
 * The progress callback of mbd_basin is serialised but may come from any
 * OpenMP thread, hence MPI_THREAD_SERIALIZED. */
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include <mpi.h>

#include "mbd-run/cli.h"
#include "mbd-run/mpi.h"

enum { TAG_PROGRESS = 7101, TAG_CANCEL = 7102, TAG_STOP = 7103 };

static int started, rank_, size_ = 1;

static int launched_by_mpi(void) { return cli_mpi_launcher(NULL, NULL, 0); }

int mbdmpi_start(void)
{
  int provided = 0, flag = 0;
  if (started) return size_;
  if (!launched_by_mpi()) return 1;
  MPI_Initialized(&flag);
  if (!flag && MPI_Init_thread(NULL, NULL, MPI_THREAD_SERIALIZED, &provided) != MPI_SUCCESS) {
    fprintf(stderr, "mbd-run: MPI_Init_thread failed\n");
    return -1;
  }
  started = 1;
  MPI_Comm_rank(MPI_COMM_WORLD, &rank_);
  MPI_Comm_size(MPI_COMM_WORLD, &size_);
  if (!flag && provided < MPI_THREAD_SERIALIZED && size_ > 1) {
    /* OpenMP threads would call MPI (serialised): without the support, use
     * one thread per rank */
    if (rank_ == 0)
      fprintf(stderr, "mbd-run: the MPI library does not support MPI_THREAD_SERIALIZED; "
                      "using one thread per rank\n");
    started = 2;
  }
  return size_;
}

int mbdmpi_rank(void) { return started ? rank_ : 0; }
int mbdmpi_size(void) { return started ? size_ : 1; }

void mbdmpi_stop(void)
{
  int fin = 0;
  if (!started) return;
  MPI_Finalized(&fin);
  if (!fin) MPI_Finalize();
  started = 0;
  rank_ = 0;
  size_ = 1;
}

int mbdmpi_all_ok(int ok)
{
  int in = ok != 0, out = in;
  if (!started) return in;
  if (MPI_Allreduce(&in, &out, 1, MPI_INT, MPI_MIN, MPI_COMM_WORLD) != MPI_SUCCESS) return 0;
  return out;
}

int mbdmpi_bcast_doubles(double *x, int n)
{
  if (!started) return 0;
  return MPI_Bcast(x, n, MPI_DOUBLE, 0, MPI_COMM_WORLD) == MPI_SUCCESS ? 0 : -1;
}

int mbdmpi_bcast_ints(int *x, long n)
{
  const long chunk = 1L << 28;
  if (!started) return 0;
  for (long k = 0; k < n; k += chunk) {
    int c = (int)(n - k < chunk ? n - k : chunk);
    if (MPI_Bcast(x + k, c, MPI_INT, 0, MPI_COMM_WORLD) != MPI_SUCCESS) return -1;
  }
  return 0;
}

int mbdmpi_bcast_bytes(void *x, size_t n)
{
  const size_t chunk = (size_t)1 << 30;
  if (!started) return 0;
  for (size_t k = 0; k < n; k += chunk) {
    int c = (int)(n - k < chunk ? n - k : chunk);
    if (MPI_Bcast((char *)x + k, c, MPI_BYTE, 0, MPI_COMM_WORLD) != MPI_SUCCESS) return -1;
  }
  return 0;
}

int mbdmpi_sweep_share(void *ctx, mbd_sweep_point *pts, int i0, int cnt)
{
  volatile sig_atomic_t *cancel = ctx;
  int stop = 0;
  if (!started) return cancel && *cancel ? 1 : 0;
  /* same binary on every rank: the points travel as bytes */
  for (int j = 0; j < cnt; j++)
    if (MPI_Bcast(&pts[i0 + j], (int)sizeof pts[0], MPI_BYTE, j % size_, MPI_COMM_WORLD) != MPI_SUCCESS)
      return -1;
  if (rank_ == 0) stop = cancel && *cancel;
  if (MPI_Bcast(&stop, 1, MPI_INT, 0, MPI_COMM_WORLD) != MPI_SUCCESS) return -1;
  return stop;
}

/* the units (groups of `group` items) of rank q: q, q + size, ...; their
 * items packed in order into buf (to) or out of it (!to) */
static size_t mfpt_pack(char *items, char *buf, size_t item_size, long n, long group, int q, int to)
{
  size_t at = 0;
  for (long u0 = (long)q * group; u0 < n; u0 += (long)size_ * group) {
    size_t len = (size_t)(u0 + group < n ? group : n - u0) * item_size;
    if (buf) {
      if (to) memcpy(buf + at, items + (size_t)u0 * item_size, len);
      else memcpy(items + (size_t)u0 * item_size, buf + at, len);
    }
    at += len;
  }
  return at;
}

int mbdmpi_mfpt_share(void *ctx, void *items, size_t item_size, long n, long group)
{
  int *counts = NULL, *displs = NULL, ok;
  char *mine = NULL, *all = NULL;
  double total = (double)n * (double)item_size;
  (void)ctx;
  if (!started || size_ == 1) return items ? 0 : -1;
  /* the same on every rank: arguments, and whether the exchange fits an int count */
  int fits = total < 2147483647.0;
  ok = items != NULL && group >= 1 && fits;
  if (ok) {
    counts = malloc((size_t)size_ * sizeof *counts);
    displs = malloc((size_t)size_ * sizeof *displs);
    mine = malloc(mfpt_pack(items, NULL, item_size, n, group, rank_, 1) + 1);
    all = malloc((size_t)total + 1);
    ok = counts && displs && mine && all;
  }
  if (!mbdmpi_all_ok(ok)) {
    if (items && !fits && rank_ == 0)
      fprintf(stderr, "mbd-run: %.3g bytes to exchange between the MPI ranks (at most 2^31 - 1)\n", total);
    free(counts);
    free(displs);
    free(mine);
    free(all);
    return -1;
  }
  int off = 0;
  for (int q = 0; q < size_; q++) {
    counts[q] = (int)mfpt_pack(items, NULL, item_size, n, group, q, 1);
    displs[q] = off;
    off += counts[q];
  }
  mfpt_pack(items, mine, item_size, n, group, rank_, 1);
  int rc = MPI_Allgatherv(mine, counts[rank_], MPI_BYTE, all, counts, displs, MPI_BYTE, MPI_COMM_WORLD) == MPI_SUCCESS
               ? 0
               : -1;
  if (rc == 0)
    for (int q = 0; q < size_; q++)
      if (q != rank_) mfpt_pack(items, all + displs[q], item_size, n, group, q, 0);
  free(counts);
  free(displs);
  free(mine);
  free(all);
  return rc;
}

static int stop_sent, stop_got;

void mbdmpi_cancel_send(void)
{
  int one = 1;
  /* started == 2: no MPI from the OpenMP threads; the exchange tells */
  if (started != 1 || rank_ != 0 || stop_sent) return;
  for (int q = 1; q < size_; q++) MPI_Send(&one, 1, MPI_INT, q, TAG_STOP, MPI_COMM_WORLD);
  stop_sent = 1;
}

int mbdmpi_cancel_poll(void)
{
  int flag = 0, dummy;
  if (started != 1 || rank_ == 0) return 0;
  if (stop_got) return 1;
  MPI_Iprobe(0, TAG_STOP, MPI_COMM_WORLD, &flag, MPI_STATUS_IGNORE);
  if (flag) {
    MPI_Recv(&dummy, 1, MPI_INT, 0, TAG_STOP, MPI_COMM_WORLD, MPI_STATUS_IGNORE);
    stop_got = 1;
  }
  return stop_got;
}

void mbdmpi_cancel_drain(void)
{
  int sent = stop_sent, dummy;
  if (!started) return;
  MPI_Bcast(&sent, 1, MPI_INT, 0, MPI_COMM_WORLD);
  if (rank_ != 0 && sent && !stop_got) {
    MPI_Recv(&dummy, 1, MPI_INT, 0, TAG_STOP, MPI_COMM_WORLD, MPI_STATUS_IGNORE);
    stop_got = 1;
  }
}

enum { CELL_INTS = 5 };

static void pack(const mbd_basin_cell *c, int *q)
{
  q[0] = c->cls;
  q[1] = c->outcome;
  q[2] = c->fail;
  q[3] = c->steps;
  q[4] = c->period;
}

static void unpack(const int *q, mbd_basin_cell *c)
{
  c->cls = q[0];
  c->outcome = q[1];
  c->fail = q[2];
  c->steps = q[3];
  c->period = q[4];
}

int mbdmpi_bcast_cells(mbd_basin_cell *cells, long n)
{
  int *buf;
  int rc;
  if (!started) return 0;
  if ((double)n * CELL_INTS > 1e12) return -1;
  buf = malloc((size_t)n * CELL_INTS * sizeof *buf + 1);
  if (!mbdmpi_all_ok(buf != NULL)) {
    free(buf);
    return -1;
  }
  if (rank_ == 0)
    for (long k = 0; k < n; k++) pack(&cells[k], buf + k * CELL_INTS);
  rc = mbdmpi_bcast_ints(buf, n * CELL_INTS);
  if (rc == 0 && rank_ != 0)
    for (long k = 0; k < n; k++) unpack(buf + k * CELL_INTS, &cells[k]);
  free(buf);
  return rc;
}

/* cells owned by rank r out of total */
static long owned(long total, int r, int size)
{
  return total / size + (r < total % size ? 1 : 0);
}

typedef struct run_ctx {
  /* all ranks */
  long n_other;                 /* cells of other ranks, marked done */
  long own_total;
  volatile sig_atomic_t stop;   /* the cancel flag passed to mbd_basin on ranks > 0 */
  int got_cancel;
  /* rank 0 */
  mbd_basin_progress progress;
  void *ctx;
  volatile sig_atomic_t *cancel;
  long total;
  long *done_of;                /* own cells done per rank */
  int *final;                   /* final report received per rank */
  int *cancel_sent;
  int *peer_got_cancel;
  long own_done;
  long last_shown;              /* the last total passed to progress */
  struct timespec last_report;  /* ranks > 0: when progress was last sent */
} run_ctx;

static void send_cancels(run_ctx *r)
{
  int dummy = 1;
  for (int q = 1; q < size_; q++)
    if (!r->final[q] && !r->cancel_sent[q]) {
      MPI_Send(&dummy, 1, MPI_INT, q, TAG_CANCEL, MPI_COMM_WORLD);
      r->cancel_sent[q] = 1;
    }
}

/* rank 0: receive every pending progress report */
static void poll_reports(run_ctx *r)
{
  for (;;) {
    int flag = 0;
    MPI_Status st;
    long msg[3];
    MPI_Iprobe(MPI_ANY_SOURCE, TAG_PROGRESS, MPI_COMM_WORLD, &flag, &st);
    if (!flag) break;
    MPI_Recv(msg, 3, MPI_LONG, st.MPI_SOURCE, TAG_PROGRESS, MPI_COMM_WORLD, MPI_STATUS_IGNORE);
    r->done_of[st.MPI_SOURCE] = msg[0];
    if (msg[1]) r->final[st.MPI_SOURCE] = 1;
    if (msg[2]) r->peer_got_cancel[st.MPI_SOURCE] = 1;
  }
}

static long sum_done(const run_ctx *r)
{
  long d = r->own_done;
  for (int q = 1; q < size_; q++) d += r->done_of[q];
  return d;
}

static int root_progress(void *vctx, long done, long total)
{
  run_ctx *r = vctx;
  (void)total;
  r->own_done = done - r->n_other;
  poll_reports(r);
  if (r->cancel && *r->cancel) send_cancels(r);
  long d = sum_done(r);
  if (d == r->last_shown) return 0;
  r->last_shown = d;
  if (r->progress && r->progress(r->ctx, d, r->total)) {
    /* the caller's progress asked to stop: as a cancel */
    send_cancels(r);
    return 1;
  }
  return 0;
}

static void report(run_ctx *r, long own_done, int fin)
{
  long msg[3] = {own_done, fin, r->got_cancel};
  MPI_Send(msg, 3, MPI_LONG, 0, TAG_PROGRESS, MPI_COMM_WORLD);
}

static void poll_cancel(run_ctx *r)
{
  int flag = 0;
  if (r->got_cancel) return;
  MPI_Iprobe(0, TAG_CANCEL, MPI_COMM_WORLD, &flag, MPI_STATUS_IGNORE);
  if (flag) {
    int dummy;
    MPI_Recv(&dummy, 1, MPI_INT, 0, TAG_CANCEL, MPI_COMM_WORLD, MPI_STATUS_IGNORE);
    r->got_cancel = 1;
    r->stop = 1;
  }
}

static int peer_progress(void *vctx, long done, long total)
{
  run_ctx *r = vctx;
  struct timespec now;
  (void)total;
  poll_cancel(r);
  /* at most ten reports a second */
  clock_gettime(CLOCK_MONOTONIC, &now);
  if ((now.tv_sec - r->last_report.tv_sec) * 1000000000L + (now.tv_nsec - r->last_report.tv_nsec) >=
      100000000L) {
    report(r, done - r->n_other, 0);
    r->last_report = now;
  }
  return r->stop ? 1 : 0;
}

int mbdmpi_basin(const mbd_model *m, const mbd_gait_opts *o, const double *p, const double *vstar,
                 const mbd_basin_spec *s, mbd_basin_cell *cells, mbd_basin_progress progress,
                 void *ctx, volatile sig_atomic_t *cancel, long *n_done, mbd_err *err)
{
  if (!started || size_ == 1)
    return mbd_basin(m, o, p, vstar, s, cells, progress, ctx, cancel, n_done, err);
  if (n_done) *n_done = 0;
  if (!s || !cells) return mbd_err_set(err, MBD_EINVAL, "basin: missing argument");

  long total = (long)s->nx * s->ny, mine = owned(total, rank_, size_);
  run_ctx r;
  mbd_basin_spec ls = *s;
  unsigned char *mark = NULL;
  int *buf = NULL, *counts = NULL, *displs = NULL, rc = MBD_OK;
  mbd_err lerr;
  memset(&r, 0, sizeof r);
  mbd_err_clear(&lerr);
  if (started == 2) ls.threads = 1;
  r.own_total = mine;
  r.total = total;
  r.progress = progress;
  r.ctx = ctx;
  r.cancel = cancel;

  /* mark the other ranks' cells as done (remember which) */
  int ok = (mark = calloc((size_t)total, 1)) != NULL &&
           (buf = malloc(((size_t)mine + 1) * CELL_INTS * sizeof *buf)) != NULL;
  if (rank_ == 0)
    ok = ok && (r.done_of = calloc((size_t)size_, sizeof *r.done_of)) &&
         (r.final = calloc((size_t)size_, sizeof *r.final)) &&
         (r.cancel_sent = calloc((size_t)size_, sizeof *r.cancel_sent)) &&
         (r.peer_got_cancel = calloc((size_t)size_, sizeof *r.peer_got_cancel)) &&
         (counts = calloc((size_t)size_, sizeof *counts)) &&
         (displs = calloc((size_t)size_, sizeof *displs));
  if (!mbdmpi_all_ok(ok)) {
    rc = mbd_err_set(err, MBD_ENOMEM, "out of memory (on some MPI rank)");
    goto done;
  }
  if ((double)total * CELL_INTS > 2147483647.0) {   /* the same on every rank */
    rc = mbd_err_set(err, MBD_ELIMIT, "basin: too many cells for MPI (at most 429496729)");
    goto done;
  }
  for (long k = 0; k < total; k++)
    if (k % size_ != rank_ && cells[k].cls == MBD_BASIN_NOT_COMPUTED) {
      mark[k] = 1;
      cells[k].cls = MBD_BASIN_UNDECIDED;   /* any class but NOT_COMPUTED: skipped */
    }
  /* every other rank's cell counts as done in this rank's mbd_basin */
  r.n_other = total - mine;
  {
    long kept_own = 0;
    for (long k = rank_; k < total; k += size_)
      if (cells[k].cls != MBD_BASIN_NOT_COMPUTED) kept_own++;
    r.own_done = kept_own;
  }

  int lrc;
  if (rank_ == 0) {
    r.last_shown = -1;
    lrc = mbd_basin(m, o, p, vstar, &ls, cells, root_progress, &r, cancel, NULL, &lerr);
    if (lrc != MBD_OK || (cancel && *cancel)) send_cancels(&r);
    /* wait for every rank's final report; keep the bar moving and SIGINT alive */
    for (;;) {
      int all = 1;
      poll_reports(&r);
      for (int q = 1; q < size_; q++)
        if (!r.final[q]) all = 0;
      if (cancel && *cancel) send_cancels(&r);
      long d = sum_done(&r);
      if (progress && d != r.last_shown) {
        r.last_shown = d;
        if (progress(ctx, d, total)) send_cancels(&r);
      }
      if (all) break;
      struct timespec ts = {0, 20 * 1000 * 1000};
      nanosleep(&ts, NULL);
    }
  } else {
    /* ranks > 0 never look at the caller's cancel or progress */
    lrc = mbd_basin(m, o, p, vstar, &ls, cells, peer_progress, &r, &r.stop, NULL, &lerr);
    long own_done = 0;
    for (long k = rank_; k < total; k += size_)
      if (cells[k].cls != MBD_BASIN_NOT_COMPUTED) own_done++;
    report(&r, own_done, 1);
  }
  /* drain: tell each rank whether a cancel is still on its way to it (sent
   * after it had looked for the last time), so that it receives it */
  {
    int *pending = calloc((size_t)size_, sizeof *pending);
    if (!pending) {
      MPI_Abort(MPI_COMM_WORLD, 1);
      return MBD_ENOMEM;
    }
    if (rank_ == 0)
      for (int q = 1; q < size_; q++) pending[q] = r.cancel_sent[q] && !r.peer_got_cancel[q];
    MPI_Bcast(pending, size_, MPI_INT, 0, MPI_COMM_WORLD);
    if (rank_ != 0 && pending[rank_] && !r.got_cancel) {
      int dummy;
      MPI_Recv(&dummy, 1, MPI_INT, 0, TAG_CANCEL, MPI_COMM_WORLD, MPI_STATUS_IGNORE);
    }
    free(pending);
  }
  /* an error on any rank */
  if (!mbdmpi_all_ok(lrc == MBD_OK)) {
    if (lrc != MBD_OK) {
      if (err) *err = lerr;
      rc = lrc;
    } else {
      rc = mbd_err_set(err, MBD_EINVAL, "basin: failed on another MPI rank");
    }
    goto done;
  }
  /* gather the own cells to rank 0 */
  for (long k = rank_, t = 0; k < total; k += size_, t++) pack(&cells[k], buf + t * CELL_INTS);
  if (rank_ == 0) {
    int off = 0;
    for (int q = 0; q < size_; q++) {
      counts[q] = (int)(owned(total, q, size_) * CELL_INTS);
      displs[q] = off;
      off += counts[q];
    }
  }
  int *all = NULL;
  if (rank_ == 0) {
    all = malloc(((size_t)total + 1) * CELL_INTS * sizeof *all);
    if (!all) MPI_Abort(MPI_COMM_WORLD, 1);
  }
  if (MPI_Gatherv(buf, (int)(mine * CELL_INTS), MPI_INT, all, counts, displs, MPI_INT, 0,
                  MPI_COMM_WORLD) != MPI_SUCCESS) {
    free(all);
    rc = mbd_err_set(err, MBD_EIO, "basin: MPI_Gatherv failed");
    goto done;
  }
  if (rank_ == 0) {
    long d = 0;
    for (int q = 0; q < size_; q++) {
      const int *src = all + displs[q];
      for (long k = q, t = 0; k < total; k += size_, t++) unpack(src + t * CELL_INTS, &cells[k]);
    }
    for (long k = 0; k < total; k++)
      if (cells[k].cls != MBD_BASIN_NOT_COMPUTED) d++;
    if (n_done) *n_done = d;
    free(all);
  } else {
    /* restore the other ranks' cells as they came in */
    for (long k = 0; k < total; k++)
      if (mark[k]) memset(&cells[k], 0, sizeof cells[k]);
  }
done:
  free(mark);
  free(buf);
  free(counts);
  free(displs);
  free(r.done_of);
  free(r.final);
  free(r.cancel_sent);
  free(r.peer_got_cancel);
  return rc;
}
