/* tests/test_basin.c — basins of attraction (libmbd/gait/basin.c): an 8 × 6
 * slice phi1 × phi1' around the compass walker's fixed point, 15 maps per
 * cell: identical cells with 1 and 2 threads, the cell at v* converged, a far
 * cell fallen by a named fail condition, the classification of single cells
 * checked against a hand iteration of mbd_gait_map, a false v* turning the
 * real fixed point into an "other cycle", the labels round trip, and a
 * cancel after k cells followed by a resume equal to an uninterrupted run. */
#include <math.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "libmbd/mbd.h"
#include "libmbd/gait/basin.h"
#include "tests/tap.h"

#ifndef MBD_SRCDIR
#define MBD_SRCDIR "."
#endif

#define NX 8
#define NY 6
#define NCELL (NX * NY)

static mbd_model *load(void)
{
  char path[4096];
  mbd_err err;
  const char *src = getenv("MBD_SRCDIR");
  snprintf(path, sizeof path, "%s/models/compass.xml", src ? src : MBD_SRCDIR);
  mbd_model *m = mbd_model_load(path, 0, NULL, &err);
  if (!m) tap_diag("load: %s", err.msg);
  return m;
}

typedef struct prog {
  long calls, last, bad_order, total;
  long cancel_after;
  volatile sig_atomic_t *flag;
} prog;

static int on_progress(void *ctx, long done, long total)
{
  prog *p = ctx;
  p->calls++;
  if (done <= p->last || done > total) p->bad_order++;
  p->last = done;
  p->total = total;
  if (p->flag && p->cancel_after > 0 && done >= p->cancel_after) *p->flag = 1;
  return 0;
}

static int count(const mbd_basin_cell *c, int cls)
{
  int n = 0;
  for (int k = 0; k < NCELL; k++) n += c[k].cls == cls;
  return n;
}

/* the classification of one cell, by hand from mbd_gait_map */
static int hand_class(mbd_gait *g, const double *v0, const double *vstar, int steps, double tol,
                      int *nsteps, int *outcome, int *fail)
{
  double v[3], sv[3];
  mbd_step_info info;
  mbd_err err;
  memcpy(v, v0, sizeof v);
  *nsteps = 0;
  *outcome = MBD_OUT_COMPLETED;
  *fail = -1;
  for (int k = 0; k <= steps; k++) {
    double d = 0.0;
    for (int i = 0; i < 3; i++) d = fmax(d, fabs(v[i] - vstar[i]));
    if (d < tol) return MBD_BASIN_CONVERGED;
    if (k == steps) break;
    int rc = mbd_gait_map(g, v, sv, &info, &err);
    *nsteps = k + 1;
    if (info.outcome != MBD_OUT_COMPLETED && info.outcome != MBD_OUT_RUNNING) {
      *outcome = info.outcome;
      *fail = info.fail;
      return MBD_BASIN_FELL;
    }
    if (rc != MBD_OK) return MBD_BASIN_ERROR;
    memcpy(v, sv, sizeof v);
  }
  return -1;   /* undecided or a cycle: not classified here */
}

int main(void)
{
  mbd_model *m = load();
  mbd_err err;
  mbd_gait *g;
  double vstar[3] = {0.15, -1.0, -1.0};
  mbd_fp_result fp;
  mbd_basin_spec s;
  static mbd_basin_cell c1[NCELL], c2[NCELL], c3[NCELL], c4[NCELL];
  char lab[128];

  if (!m) return tap_ok(0, "load models/compass.xml"), tap_done();
  g = mbd_gait_alloc(m, NULL, &err);
  if (!g || mbd_gait_fixedpoint(g, vstar, &fp, NULL, NULL, &err) != MBD_OK || !fp.converged) {
    tap_ok(0, "fixed point of the compass walker: %s", err.msg);
    return tap_done();
  }
  tap_diag("v* = (%.10f, %.10f, %.10f)", vstar[0], vstar[1], vstar[2]);

  /* the grid puts v* at the centre of cell (3, 1) */
  const double dx = 0.0125, dy = 0.12;
  mbd_basin_spec_default(&s);
  tap_ok(s.steps == 30 && s.tol == 1e-6 && s.max_period == 4, "defaults: 30 steps, tol 1e-6, periods <= 4");
  s.ix = 0;
  s.iy = 1;
  s.x0 = vstar[0] - 3.5 * dx;
  s.x1 = vstar[0] + 4.5 * dx;
  s.nx = NX;
  s.y0 = vstar[1] - 1.5 * dy;
  s.y1 = vstar[1] + 4.5 * dy;
  s.ny = NY;
  s.steps = 15;
  tap_ok(fabs(mbd_basin_x(&s, 3) - vstar[0]) < 1e-15 && fabs(mbd_basin_y(&s, 1) - vstar[1]) < 1e-15,
         "cell centres: (3, 1) is v*");

  /* 1 thread, 2 threads */
  prog p1 = {0}, p2 = {0};
  long nd = 0;
  s.threads = 1;
  int rc1 = mbd_basin(m, NULL, mbd_gait_data(g)->p, vstar, &s, c1, on_progress, &p1, NULL, &nd, &err);
  tap_ok(rc1 == MBD_OK && nd == NCELL, "basin with 1 thread: rc %d, %ld cells done", rc1, nd);
  tap_ok(p1.calls == NCELL && p1.bad_order == 0 && p1.last == NCELL && p1.total == NCELL,
         "progress: %ld calls, increasing, ending at %ld/%ld", p1.calls, p1.last, p1.total);
  s.threads = 2;
  int rc2 = mbd_basin(m, NULL, mbd_gait_data(g)->p, vstar, &s, c2, on_progress, &p2, NULL, &nd, &err);
  tap_ok(rc2 == MBD_OK && nd == NCELL, "basin with 2 threads: rc %d", rc2);
  tap_ok(p2.calls == NCELL && p2.bad_order == 0, "progress with 2 threads serialised and increasing");
  tap_ok(memcmp(c1, c2, sizeof c1) == 0, "1 and 2 threads give identical cell arrays");
  {
    static mbd_basin_cell c5[NCELL];
    s.threads = 3;   /* more threads than cells per thread on 2 cores; dynamic order differs */
    int rc3 = mbd_basin(m, NULL, mbd_gait_data(g)->p, vstar, &s, c5, NULL, NULL, NULL, &nd, &err);
    tap_ok(rc3 == MBD_OK && memcmp(c1, c5, sizeof c1) == 0, "3 threads give the same cell array too");
  }
  tap_ok(count(c1, MBD_BASIN_NOT_COMPUTED) == 0, "every cell computed");
  tap_diag("converged %d, fell %d, other %d, undecided %d, error %d", count(c1, MBD_BASIN_CONVERGED),
           count(c1, MBD_BASIN_FELL), count(c1, MBD_BASIN_OTHER_CYCLE), count(c1, MBD_BASIN_UNDECIDED),
           count(c1, MBD_BASIN_ERROR));
  for (int j = NY - 1; j >= 0; j--) {
    char row[NX + 1];
    for (int i = 0; i < NX; i++) row[i] = "-CFOUE"[c1[j * NX + i].cls];
    row[NX] = '\0';
    tap_diag("%s   phi1' = %.4f", row, mbd_basin_y(&s, j));
  }

  const mbd_basin_cell *at = &c1[1 * NX + 3];
  tap_ok(at->cls == MBD_BASIN_CONVERGED && at->steps == 0, "the cell at v* is converged (%s, %d steps)",
         mbd_basin_class_name(at->cls), at->steps);
  const mbd_basin_cell *far = &c1[(NY - 1) * NX + NX - 1];   /* phi1 = v* + 0.056, phi1' = v* + 0.48 */
  mbd_basin_fail_label(m, far, lab, sizeof lab);
  tap_ok(far->cls == MBD_BASIN_FELL && far->outcome == MBD_OUT_FAIL && far->fail >= 0 &&
         strcmp(lab, m->fail_names[far->fail]) == 0 && far->steps >= 1,
         "the far cell (7, 5) fell by a named fail condition: %s '%s' after %d steps",
         mbd_basin_class_name(far->cls), lab, far->steps);
  {
    /* a 3 x 3 grid of spacing 1e-5 around v*: all converge, the off-centre
     * cells after some maps */
    mbd_basin_spec n = s;
    mbd_basin_cell near[9];
    int nconv = 0, nsteps = 0;
    n.nx = n.ny = 3;
    n.x0 = vstar[0] - 1.5e-5;
    n.x1 = vstar[0] + 1.5e-5;
    n.y0 = vstar[1] - 1.5e-5;
    n.y1 = vstar[1] + 1.5e-5;
    n.threads = 2;
    memset(near, 0, sizeof near);
    int rc = mbd_basin(m, NULL, NULL, vstar, &n, near, NULL, NULL, NULL, NULL, &err);
    for (int k = 0; k < 9; k++) {
      nconv += near[k].cls == MBD_BASIN_CONVERGED;
      if (k != 4 && near[k].steps > 0 && near[k].steps <= 15) nsteps++;
    }
    tap_ok(rc == MBD_OK && nconv == 9 && nsteps == 8 && near[4].steps == 0,
           "a 3 x 3 grid 1e-5 around v* converges (%d of 9; %d after 1..15 maps, e.g. %d)", nconv, nsteps,
           near[0].steps);
  }

  /* every cell against the hand iteration (converged/fell exactly; the rest
   * must not be converged or fallen within 15 maps) */
  {
    int bad = 0, checked = 0;
    for (int k = 0; k < NCELL; k++) {
      double v[3] = {vstar[0], vstar[1], vstar[2]};
      int ns, out, fl;
      v[0] = mbd_basin_x(&s, k % NX);
      v[1] = mbd_basin_y(&s, k / NX);
      int hc = hand_class(g, v, vstar, 15, 1e-6, &ns, &out, &fl);
      checked++;
      if (hc == MBD_BASIN_CONVERGED || hc == MBD_BASIN_FELL || hc == MBD_BASIN_ERROR) {
        if (c1[k].cls != hc || c1[k].steps != ns || (hc == MBD_BASIN_FELL && (c1[k].outcome != out || c1[k].fail != fl)))
          bad++;
      } else if (c1[k].cls != MBD_BASIN_UNDECIDED && c1[k].cls != MBD_BASIN_OTHER_CYCLE) {
        bad++;
      } else if (c1[k].cls == MBD_BASIN_UNDECIDED && c1[k].steps != 15) {
        bad++;
      }
    }
    tap_ok(bad == 0, "all %d cells agree with a hand iteration of mbd_gait_map (%d differ)", checked, bad);
  }

  /* labels round trip */
  {
    int bad = 0;
    for (int k = 0; k < NCELL; k++) {
      mbd_basin_cell back;
      mbd_basin_fail_label(m, &c1[k], lab, sizeof lab);
      if (mbd_basin_cell_parse(m, mbd_basin_class_name(c1[k].cls), lab, c1[k].steps, &back, &err) != MBD_OK ||
          memcmp(&back, &c1[k], sizeof back) != 0)
        bad++;
    }
    mbd_basin_cell back, zero;
    memset(&zero, 0, sizeof zero);
    int nc_ok = mbd_basin_cell_parse(m, "not-computed", "", 0, &back, &err) == MBD_OK &&
                memcmp(&back, &zero, sizeof zero) == 0;
    int bad_rejected = mbd_basin_cell_parse(m, "fell", "fell-sideways", 3, &back, &err) != MBD_OK &&
                       mbd_basin_cell_parse(m, "sideways", "", 3, &back, &err) != MBD_OK;
    tap_ok(bad == 0 && nc_ok && bad_rejected,
           "labels round trip through mbd_basin_fail_label / mbd_basin_cell_parse; unknown names refused");
  }

  /* a false v*: the real fixed point becomes an other cycle of period 1 */
  {
    double fake[3] = {vstar[0] + 0.01, vstar[1], vstar[2]};
    double v0[3] = {vstar[0], vstar[1], vstar[2]};
    mbd_basin_cell one[1];
    int rc = mbd_basin_cell_run(g, v0, fake, &s, &one[0]);
    tap_ok(rc == MBD_OK && one[0].cls == MBD_BASIN_OTHER_CYCLE && one[0].period == 1 && one[0].steps == 1,
           "a fixed point that is not v* is an other cycle (%s, period %d, after %d maps)",
           mbd_basin_class_name(one[0].cls), one[0].period, one[0].steps);
  }

  /* cancel after k cells, then resume */
  {
    volatile sig_atomic_t flag = 0;
    prog pc = {0};
    pc.flag = &flag;
    pc.cancel_after = 11;
    s.threads = 2;
    memset(c3, 0, sizeof c3);
    int rc = mbd_basin(m, NULL, mbd_gait_data(g)->p, vstar, &s, c3, on_progress, &pc, &flag, &nd, &err);
    int left = count(c3, MBD_BASIN_NOT_COMPUTED);
    tap_ok(rc == MBD_OK && nd >= 11 && nd <= 13 && left == NCELL - nd,
           "cancelled after 11 cells: %ld done (cells in flight finish), %d not computed", nd, left);
    int same = 1;
    for (int k = 0; k < NCELL; k++)
      if (c3[k].cls != MBD_BASIN_NOT_COMPUTED && memcmp(&c3[k], &c1[k], sizeof c3[k]) != 0) same = 0;
    tap_ok(same, "the cells done before the cancel equal the uninterrupted ones");
    flag = 0;
    prog pr = {0};
    pr.last = nd;
    rc = mbd_basin(m, NULL, mbd_gait_data(g)->p, vstar, &s, c3, on_progress, &pr, &flag, &nd, &err);
    tap_ok(rc == MBD_OK && nd == NCELL && pr.calls == left, "resume computes only the %d missing cells (%ld calls)",
           left, pr.calls);
    tap_ok(memcmp(c3, c1, sizeof c1) == 0, "cancel + resume equals the uninterrupted basin");
    /* a flag already set: nothing is computed */
    flag = 1;
    memset(c4, 0, sizeof c4);
    rc = mbd_basin(m, NULL, mbd_gait_data(g)->p, vstar, &s, c4, NULL, NULL, &flag, &nd, &err);
    tap_ok(rc == MBD_OK && nd == 0 && count(c4, MBD_BASIN_NOT_COMPUTED) == NCELL,
           "a cancel flag set before the start computes nothing");
  }

  /* parameters come from the caller: another slope changes the basin */
  {
    double p[64];
    memcpy(p, mbd_gait_data(g)->p, (size_t)m->np * sizeof(double));
    int ig = mbd_model_find_p(m, "gamma");
    p[ig] = 0.013;
    s.threads = 2;
    memset(c4, 0, sizeof c4);
    int rc = mbd_basin(m, NULL, p, vstar, &s, c4, NULL, NULL, NULL, &nd, &err);
    tap_ok(rc == MBD_OK && memcmp(c4, c1, sizeof c1) != 0 && c4[1 * NX + 3].cls == MBD_BASIN_CONVERGED &&
           c4[1 * NX + 3].steps == 0,
           "the parameters given are used (gamma = 0.013 gives another basin)");
  }

  /* argument errors */
  {
    mbd_basin_spec b = s;
    b.iy = b.ix;
    tap_ok(mbd_basin(m, NULL, NULL, vstar, &b, c4, NULL, NULL, NULL, NULL, &err) == MBD_EINVAL,
           "the same variable on both axes is refused: %s", err.msg);
    b = s;
    b.x1 = b.x0;
    tap_ok(mbd_basin(m, NULL, NULL, vstar, &b, c4, NULL, NULL, NULL, NULL, &err) == MBD_EINVAL,
           "an empty range is refused: %s", err.msg);
  }

  mbd_gait_free(g);
  mbd_model_free(m);
  return tap_done();
}
