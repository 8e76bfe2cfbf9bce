/* tests/test_alloc.c — the allocation-failure walk (as SQLite's and
 * CHOLMOD's test suites do): for n = 1, 2, ... make the n-th allocation of
 * libmbd and every later one fail (mbd_alloc_fail_after(n, 1)) while running
 *   mbd_model_load(models/compass.xml) -> mbd_data_alloc -> mbd_initial_state
 *   -> mbd_gait_alloc -> mbd_gait_initial_v -> mbd_gait_map
 * until the whole sequence succeeds.  Every failing n must give an error code
 * (MBD_ENOMEM) with a message, never a crash, and must leak nothing: the test
 * runs under ASan/LeakSanitizer in the sanitizer build and under valgrind in
 * `make check-valgrind`.  libxml2's and CHOLMOD's own allocations are not
 * hooked.  The final, complete run must give the same step map as a run
 * without failures. */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "libmbd/mbd.h"
#include "tests/tap.h"

#ifndef MBD_SRCDIR
#define MBD_SRCDIR "."
#endif

enum { ST_LOAD, ST_DATA, ST_INIT, ST_GAIT, ST_V, ST_MAP, ST_DONE, ST_COUNT };
static const char *stage_name[ST_COUNT] = {
  "mbd_model_load", "mbd_data_alloc", "mbd_initial_state", "mbd_gait_alloc",
  "mbd_gait_initial_v", "mbd_gait_map", "complete"
};

typedef struct result {
  int stage;          /* the stage that failed, or ST_DONE */
  int code;           /* its return code (or err.code) */
  char msg[MBD_ERR_MSG_SIZE];
  double sv[MBD_GAIT_MAX_NV];
  int nv;
  mbd_outcome outcome;
} result;

static void run(const char *path, result *r)
{
  mbd_err e;
  mbd_model *m = NULL;
  mbd_data *d = NULL;
  mbd_gait *g = NULL;
  mbd_gait_opts go;
  mbd_step_info info;
  double v[MBD_GAIT_MAX_NV];
  int rc;

  memset(r, 0, sizeof *r);
  memset(&e, 0, sizeof e);
  r->stage = ST_LOAD;
  if (!(m = mbd_model_load(path, 0, NULL, &e))) { rc = e.code; goto out; }
  r->stage = ST_DATA;
  if (!(d = mbd_data_alloc(m, &e))) { rc = e.code; goto out; }
  r->stage = ST_INIT;
  if ((rc = mbd_initial_state(m, d, &e)) < 0) goto out;
  r->stage = ST_GAIT;
  mbd_gait_opts_default(&go);
  if (!(g = mbd_gait_alloc(m, &go, &e))) { rc = e.code; goto out; }
  r->stage = ST_V;
  if ((rc = mbd_gait_initial_v(g, v, &e)) < 0) goto out;
  r->stage = ST_MAP;
  r->nv = mbd_gait_nv(g);
  if ((rc = mbd_gait_map(g, v, r->sv, &info, &e)) < 0) goto out;
  r->outcome = info.outcome;
  r->stage = ST_DONE;
  rc = MBD_OK;
out:
  r->code = rc;
  if (rc != MBD_OK) snprintf(r->msg, sizeof r->msg, "%s", e.msg);
  mbd_gait_free(g);
  mbd_data_free(d);
  mbd_model_free(m);
}

int main(void)
{
  char path[4096];
  result base, r;
  long total, n, first[ST_COUNT], last[ST_COUNT], count[ST_COUNT];
  long no_msg = 0, not_nomem = 0, bad_shown = 0;
  int finished = 0;

  snprintf(path, sizeof path, "%s/models/compass.xml", MBD_SRCDIR);
  mbd_alloc_fail_after(0, 0);
  run(path, &base);
  total = mbd_alloc_fail_after(0, 0);
  if (!tap_ok(base.stage == ST_DONE && base.outcome == MBD_OUT_COMPLETED,
              "baseline: the sequence completes without injected failures (%s)",
              base.stage == ST_DONE ? "ok" : base.msg))
    return tap_done();
  tap_diag("baseline: %ld allocations through mbd_malloc", total);

  for (int s = 0; s < ST_COUNT; s++) first[s] = last[s] = -1, count[s] = 0;
  for (n = 1; n <= total + 1000; n++) {
    mbd_alloc_fail_after(n, 1);
    run(path, &r);
    mbd_alloc_fail_after(0, 0);
    if (r.stage == ST_DONE) {
      finished = 1;
      break;
    }
    if (first[r.stage] < 0) first[r.stage] = n;
    last[r.stage] = n;
    count[r.stage]++;
    if (r.code >= 0 || r.msg[0] == '\0') {
      no_msg++;
      if (bad_shown++ < 10)
        tap_diag("n = %ld: %s failed with code %d and message '%s'", n, stage_name[r.stage], r.code,
                 r.msg);
    } else if (r.code != MBD_ENOMEM) {
      not_nomem++;
      if (bad_shown++ < 10)
        tap_diag("n = %ld: %s failed with %d (%s), not MBD_ENOMEM: %s", n, stage_name[r.stage],
                 r.code, mbd_strerror(r.code), r.msg);
    }
  }
  tap_ok(finished, "the walk ends: with the first %ld allocations granted the sequence completes",
         n - 1);
  tap_ok(finished && n - 1 <= total,
         "the walk ends within the baseline's %ld allocations (at n = %ld)", total, n);
  for (int s = 0; s < ST_DONE; s++)
    if (count[s])
      tap_diag("%s: failed for %ld values of n in [%ld, %ld]", stage_name[s], count[s], first[s],
               last[s]);
  tap_ok(count[ST_LOAD] > 0 && count[ST_DATA] > 0 && count[ST_GAIT] > 0,
         "failures were injected into loading (%ld), mbd_data_alloc (%ld) and mbd_gait_alloc (%ld)",
         count[ST_LOAD], count[ST_DATA], count[ST_GAIT]);
  tap_ok(no_msg == 0, "every one of the %ld failing n returned an error code with a message "
         "(%ld did not)", n - 1, no_msg);
  tap_ok(not_nomem == 0, "every failure is reported as MBD_ENOMEM (%ld other codes)", not_nomem);
  if (finished) {
    int same = r.outcome == MBD_OUT_COMPLETED && r.nv == base.nv;
    for (int i = 0; same && i < r.nv; i++) same = r.sv[i] == base.sv[i];
    tap_ok(same, "the completed walk gives the baseline's step map S(v) bit for bit");
  } else {
    tap_ok(0, "the completed walk gives the baseline's step map S(v) bit for bit");
  }
  /* non-sticky: only the n-th allocation fails; the run must still either
   * fail cleanly (code and message) or complete with the baseline result */
  {
    long clean = 0, bad = 0, completed_same = 0, completed_diff = 0;
    for (n = 1; n <= total; n++) {
      mbd_alloc_fail_after(n, 0);
      run(path, &r);
      mbd_alloc_fail_after(0, 0);
      if (r.stage == ST_DONE) {
        int same = r.outcome == MBD_OUT_COMPLETED && r.nv == base.nv;
        for (int i = 0; same && i < r.nv; i++) same = r.sv[i] == base.sv[i];
        if (same) completed_same++;
        else completed_diff++;
      } else if (r.code < 0 && r.msg[0] != '\0') {
        clean++;
      } else {
        bad++;
        tap_diag("single failure n = %ld: %s gave code %d, message '%s'", n, stage_name[r.stage],
                 r.code, r.msg);
      }
    }
    tap_ok(bad == 0 && completed_diff == 0,
           "single failures (non-sticky), n = 1..%ld: %ld clean errors, %ld completed as the "
           "baseline, %ld completed differently, %ld without a message", total, clean,
           completed_same, completed_diff, bad);
  }
  /* the hook itself: n = 0 disables */
  mbd_alloc_fail_after(0, 0);
  run(path, &r);
  tap_ok(r.stage == ST_DONE, "after the walk (hook disabled) the sequence completes again");
  return tap_done();
}
