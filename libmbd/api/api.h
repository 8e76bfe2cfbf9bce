/* libmbd/api/api.h — internals of the public API layer (libmbd/mbd.h): the
 * structs behind the opaque handles and the helpers the api files share.
 * Not installed; nothing here is exported from the shared library. */
#ifndef MBD_API_API_H
#define MBD_API_API_H

#include "libmbd/mbd.h"
#include "libmbd/compile/model.h"
#include "libmbd/engine/engine.h"
#include "libmbd/gait/basin.h"
#include "libmbd/gait/gait.h"
#include "libmbd/gait/linear.h"
#include "libmbd/hybrid/hybrid.h"
#include "libmbd/tape/codegen.h"
#include "libmbd/util/err.h"
#include "libmbd/xml/xml.h"

/* mbd_state: the run state and the hybrid simulator over it. */
struct mbd_state {
  const mbd_model *m;
  mbd_data *d;
  mbd_sim_opts o;
  mbd_sim *sim;            /* allocated for o; NULL after an option change */
};

/* mbd_analysis: the options and a gait analysis allocated for them (again
 * after an option changes; the parameters are kept in p). */
struct mbd_analysis {
  const mbd_model *m;
  mbd_gait_opts o;
  int threads;
  int method_set;          /* the user set method or dt (basins keep the integrator) */
  double *p;               /* np: the parameters */
  mbd_gait *g;             /* NULL until needed after an option change */
  /* the cancel hook (mbd_analysis_set_cancel): o.sim.cancel polls it through
   * mbd_api_cancel_poll, which latches `cancelled` for the rest of the call
   * (the sweep's and the basin's own cancel flag) */
  mbd_cancel_fn cancel_fn;
  void *cancel_ctx;
  volatile sig_atomic_t cancelled;
};

/* MBD_EINVAL "fn: what has n values, the model needs want" unless n == want. */
int mbd_api_check_size(const char *fn, const char *what, size_t n, size_t want, mbd_err *err);
/* A finite number from an option's text. */
int mbd_api_option_double(const char *fn, const char *name, const char *value, double *x,
                          mbd_err *err);
/* The integrator options (method, dt, rtol, atol, step_time_max): MBD_OK
 * when set, 1 when name is none of them, < 0 for a bad value. */
int mbd_api_sim_option(const char *fn, mbd_sim_opts *o, const char *name, const char *value,
                       mbd_err *err);
/* Get (set = 0) or set parameter `name` in p (np values of m). */
int mbd_api_param(const char *fn, const mbd_model *m, double *p, const char *name, double *value,
                  int set, mbd_err *err);

#endif
