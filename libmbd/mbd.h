/* libmbd/mbd.h — the public C API of libmbd, the one installed header.
 *
 *   #include <libmbd/mbd.h>        cc prog.c $(pkg-config --cflags --libs libmbd)
 *
 * Three opaque handles (doc/api.md is the reference):
 *   mbd_model     a compiled model, loaded from a file or an XML string.  It is
 *                 never changed after loading: one model may be used by any
 *                 number of threads at once.
 *   mbd_state     a simulation state of a model (time, coordinates, rates,
 *                 parameters, the enforced contacts, the integrator).  One
 *                 state per thread: a state is used by one thread at a time.
 *   mbd_analysis  a gait analysis of a model with a Poincaré <section>: step
 *                 map, Jacobian, fixed point, stability, sweep, basin.  One
 *                 analysis per thread, as a state.
 * Nothing in the library is global or thread-unsafe otherwise; the sweep and
 * the basin may use threads of their own (OpenMP) inside one call.
 *
 * Errors: every function that can fail takes an `mbd_err *` (may be NULL) and
 * returns 0 (MBD_OK) on success, > 0 for information, < 0 (an MBD_E* code) on
 * error; functions that return a handle return NULL on error.  The message
 * names what went wrong and where ("models/x.xml:12: element contact: missing
 * attribute radius").  A NULL handle, a NULL array or a wrong array size is
 * MBD_EINVAL, never a crash.  Sizes are element counts.
 *
 * Versioning: MBD_API_VERSION counts the interface; the shared library's
 * soname follows libtool's -version-info (doc/api.md says when it changes).
 * Only the names declared here are exported from the shared library. */
#ifndef MBD_MBD_H
#define MBD_MBD_H

#include <stddef.h>

#ifdef __cplusplus
extern "C" {
#endif

#if defined(__GNUC__) && __GNUC__ >= 4
#define MBD_API __attribute__((visibility("default")))
#else
#define MBD_API
#endif

#define MBD_VERSION "0.1.0"   /* the package version */
#define MBD_API_VERSION 2     /* this header's interface (doc/api.md) */

/* The package version of the library that is running ("0.1.0"). */
MBD_API const char *mbd_version(void);
/* MBD_API_VERSION of the library that is running. */
MBD_API int mbd_api_version(void);

/* ---- errors ------------------------------------------------------------ */

#define MBD_CODES(X)                                                        \
  X(MBD_OK,          0, "success")                                          \
  X(MBD_EVENT,       1, "event located")                                    \
  X(MBD_RETRY,       2, "step rejected, retry with a smaller step")         \
  X(MBD_ENOMEM,     -1, "out of memory")                                    \
  X(MBD_EINVAL,     -2, "invalid argument")                                 \
  X(MBD_EIO,        -3, "input/output error")                               \
  X(MBD_EXML,       -4, "malformed XML")                                    \
  X(MBD_ESCHEMA,    -5, "model does not follow the schema")                 \
  X(MBD_ESYNTAX,    -6, "expression syntax error")                          \
  X(MBD_ENAME,      -7, "unknown, duplicate or circular name")              \
  X(MBD_EMODEL,     -8, "invalid model")                                    \
  X(MBD_ELIMIT,     -9, "limit exceeded")                                   \
  X(MBD_ESINGULAR, -10, "singular or indefinite matrix")                    \
  X(MBD_ENOCONV,   -11, "iteration did not converge")                       \
  X(MBD_ENONFINITE,-12, "non-finite value")                                 \
  X(MBD_ESTEP,     -13, "integration step size underflow")                  \
  X(MBD_ELAPACK,   -14, "LAPACK reported an error")                         \
  X(MBD_ECHOLMOD,  -15, "CHOLMOD reported an error")                        \
  X(MBD_EDOMAIN,   -16, "argument outside the domain of a function")      \
  X(MBD_ECANCEL,   -17, "cancelled")

enum mbd_code {
#define MBD_X_ENUM(name, value, text) name = value,
  MBD_CODES(MBD_X_ENUM)
#undef MBD_X_ENUM
};

#define MBD_ERR_MSG_SIZE 512

typedef struct mbd_err {
  int code;                     /* one of enum mbd_code */
  char msg[MBD_ERR_MSG_SIZE];   /* human-readable, without trailing newline */
} mbd_err;

/* Text of a code ("out of memory"); "unknown error code" for others. */
MBD_API const char *mbd_strerror(int code);

/* ---- the compiled model ------------------------------------------------ */

typedef struct mbd_model mbd_model;

/* What a model has names for (mbd_model_count, _name, _index):
 *   MBD_COORD    the generalized coordinates q
 *   MBD_STATE    the state variables [q | qd]: "phi1", ..., "phi1'", ...
 *   MBD_PARAM    the parameters (tape inputs: a change never recompiles)
 *   MBD_CONTACT  the unilateral contacts (feet, stops)
 *   MBD_SECTION  the Poincaré section's independent variables v (0 without
 *                a <section>): names as MBD_STATE ("phi1", "phi1'") */
typedef enum { MBD_COORD = 0, MBD_STATE, MBD_PARAM, MBD_CONTACT, MBD_SECTION } mbd_item;

/* Load, override parameters ("name=value", n_set of them; set may be NULL
 * when n_set = 0; a value may be an expression of the model's parameters)
 * and compile.  From a string: len bytes (0: up to the terminating NUL);
 * `name` stands for the file name in messages (NULL: "<string>").  The model
 * file format is doc/model-format.md.  $MBD_CODEGEN=on|auto compiles the
 * model's equations to machine code (doc/performance.md); default: off. */
MBD_API mbd_model *mbd_model_open(const char *path, size_t n_set, const char *const *set,
                                  mbd_err *err);
MBD_API mbd_model *mbd_model_open_string(const char *xml, size_t len, const char *name,
                                         size_t n_set, const char *const *set, mbd_err *err);
MBD_API void mbd_model_close(mbd_model *m);   /* NULL: nothing */

MBD_API const char *mbd_model_name(const mbd_model *m);   /* <model name>; NULL for NULL */
MBD_API int mbd_model_dim(const mbd_model *m);             /* 2 or 3; -1 for NULL */
/* Number of items of a kind; -1 for a NULL model or an unknown kind. */
MBD_API int mbd_model_count(const mbd_model *m, mbd_item kind);
/* Name of item i into buf (size bytes, NUL-terminated, truncated to fit);
 * returns the length of the whole name (as snprintf: >= size means it was
 * truncated), or -1 for a NULL model or buf (size > 0), an unknown kind or
 * i out of range. */
MBD_API int mbd_model_name_of(const mbd_model *m, mbd_item kind, int i, char *buf, size_t size);
/* Index of a name (exact match) among the items of a kind, or -1. */
MBD_API int mbd_model_index(const mbd_model *m, mbd_item kind, const char *name);
/* Section variable i as an index into [q | qd] (0 .. 2 nq - 1), or -1. */
MBD_API int mbd_model_section_var(const mbd_model *m, int i);
/* The default value of parameter i (NaN when out of range). */
MBD_API double mbd_model_param_default(const mbd_model *m, int i);

/* ---- a simulation state ------------------------------------------------ */

typedef struct mbd_state mbd_state;

/* A new state at the model's initial state (<initial>) with the model's
 * parameters; the RK4 integrator at dt = 1e-3 (the paper's). */
MBD_API mbd_state *mbd_state_new(const mbd_model *m, mbd_err *err);
MBD_API void mbd_state_free(mbd_state *s);   /* NULL: nothing */
MBD_API const mbd_model *mbd_state_model(const mbd_state *s);

/* Integrator options by name, values as text:
 *   method         "rk4" (fixed step, default) or "dopri5" (adaptive)
 *   dt             the RK4 step, the first dopri5 step (default 1e-3)
 *   rtol, atol     dopri5 tolerances (default 1e-10)
 *   step_time_max  a run ends as MBD_RUN_TIMEOUT after this long without an
 *                  impact (default 10 s)
 * MBD_ENAME for an unknown name, MBD_EINVAL for a bad value. */
MBD_API int mbd_state_set_option(mbd_state *s, const char *name, const char *value, mbd_err *err);

/* Parameters by name (MBD_ENAME for an unknown one).  Setting one changes
 * only the parameter: call mbd_state_reset to start again from <initial>. */
MBD_API int mbd_state_set_param(mbd_state *s, const char *name, double value, mbd_err *err);
MBD_API int mbd_state_get_param(const mbd_state *s, const char *name, double *value, mbd_err *err);

/* The vectors of a state (n must be their size exactly, else MBD_EINVAL):
 *   MBD_VEC_Q       coordinates (nq)          get, set
 *   MBD_VEC_QD      rates (nq)                get, set
 *   MBD_VEC_PARAMS  parameters (np)           get, set
 *   MBD_VEC_LAMBDA  contact forces (one per constraint component, the
 *                   normal force first: MBD_VEC_LAMBDA's size is
 *                   mbd_state_size(s, MBD_VEC_LAMBDA)), as of the last
 *                   sample of a run                      get
 *   MBD_VEC_ACTIVE  1 for an enforced contact, else 0 (nc)  get, set
 * Setting q or qd does not project them onto the constraints. */
typedef enum {
  MBD_VEC_Q = 0, MBD_VEC_QD, MBD_VEC_PARAMS, MBD_VEC_LAMBDA, MBD_VEC_ACTIVE
} mbd_vec;
MBD_API int mbd_state_size(const mbd_state *s, mbd_vec which);   /* -1 for NULL or unknown */
MBD_API int mbd_state_get(const mbd_state *s, mbd_vec which, double *x, size_t n, mbd_err *err);
MBD_API int mbd_state_set(mbd_state *s, mbd_vec which, const double *x, size_t n, mbd_err *err);
MBD_API double mbd_state_time(const mbd_state *s);   /* NaN for NULL */
MBD_API int mbd_state_set_time(mbd_state *s, double t, mbd_err *err);

/* The model's initial state at the current parameters, time 0. */
MBD_API int mbd_state_reset(mbd_state *s, mbd_err *err);
/* The state at the Poincaré section from its independent values v (n =
 * mbd_model_count(m, MBD_SECTION)), the dependent ones completed on the
 * constraints (the paper's wse_dep), time 0.  MBD_EMODEL without a section. */
MBD_API int mbd_state_set_section(mbd_state *s, const double *v, size_t n, mbd_err *err);

/* ---- simulation -------------------------------------------------------- */

/* How a run ended (the out-parameter `outcome` of the simulate calls). */
typedef enum {
  MBD_RUN_COMPLETED = 1,   /* the steps asked for, or t_end without a step
                              limit, or the callback stopped the run */
  MBD_RUN_FAIL,            /* a fail condition of the model */
  MBD_RUN_LOST_CONTACT,    /* a liftoff="fail" contact turned tensile */
  MBD_RUN_STOPPED,         /* an impact left no motion */
  MBD_RUN_TIMEOUT,         /* no impact within step_time_max */
  MBD_RUN_ERROR,           /* a numerical failure (the call returns < 0) */
  MBD_RUN_TIME_LIMIT,      /* t_end came before the steps asked for */
  MBD_RUN_SLIP             /* a contact needed more friction than its mu */
} mbd_run_outcome;
/* "completed", "fail", "lost-contact", "stopped", "timeout", "error",
 * "time-limit", "slip"; "unknown" for other values. */
MBD_API const char *mbd_run_outcome_name(int outcome);

/* What a sample is (the callback's `kind`). */
typedef enum {
  MBD_SAMPLE_STEP = 0,     /* the start of the run, or an accepted integrator step */
  MBD_SAMPLE_IMPACT_BEFORE,/* just before an impact (contact: the struck one) */
  MBD_SAMPLE_IMPACT_AFTER, /* just after it */
  MBD_SAMPLE_LIFTOFF,      /* a contact released (contact: it) */
  MBD_SAMPLE_FAIL,         /* a fail condition became true (contact: its index) */
  MBD_SAMPLE_SLIP          /* a contact's friction need passed its mu (contact: it) */
} mbd_sample_kind;

/* Called with the state at every sample; read it with mbd_state_time and
 * mbd_state_get (the state may not be changed).  A non-zero return stops
 * the run (outcome MBD_RUN_COMPLETED, the state where it stopped). */
typedef int (*mbd_sample_fn)(void *ctx, const mbd_state *s, int kind, int contact);

/* Simulate from the current state until `steps` foot impacts (steps <= 0:
 * no limit), an outcome, or time t_end (absolute).  f (may be NULL) sees
 * every sample.  *outcome (may be NULL): an mbd_run_outcome; *steps_done
 * (may be NULL): the foot impacts.  The state is left at the end. */
MBD_API int mbd_state_simulate(mbd_state *s, int steps, double t_end, mbd_sample_fn f, void *ctx,
                               int *outcome, int *steps_done, mbd_err *err);
/* The same into caller arrays of room for `cap` samples: t[cap], q[cap nq]
 * and qd[cap nq] row by row, lambda[cap ncomp] (each but t may be NULL);
 * *n the samples written.  A run that needs more samples than cap stops at
 * the last one written with MBD_ELIMIT (the arrays and the state are valid
 * up to there). */
MBD_API int mbd_state_simulate_into(mbd_state *s, int steps, double t_end, size_t cap, double *t,
                                    double *q, double *qd, double *lambda, size_t *n,
                                    int *outcome, mbd_err *err);

/* Linearisation about a steady motion (an equilibrium, steady rolling) at
 * the state's parameters: `at` assigns coordinates and rates over the
 * model's <initial> ("phi=0.1, theta'=-5"; NULL or "": none), the state z is
 * every coordinate that is neither cyclic nor dependent and their rates
 * (doc/api.md).  *n: z's dimension.  With cap >= n: J (n × n, column-major,
 * may be NULL) = ∂F/∂z, re/im (n, may be NULL) its eigenvalues by
 * descending real part, *stability (may be NULL): 0 stable, 1 neutral,
 * 2 unstable, -1 no verdict (not a steady point).  With cap < n: only *n
 * and MBD_ELIMIT (call again with room).  The state itself is not changed. */
MBD_API int mbd_state_linearize(const mbd_state *s, const char *at, size_t cap, int *n, double *J,
                                double *re, double *im, int *stability, mbd_err *err);

/* ---- gait analysis ----------------------------------------------------- */

typedef struct mbd_analysis mbd_analysis;

/* An analysis of a model with a <section> (else MBD_EMODEL) at the model's
 * parameters, RK4 at dt = 1e-3, the exact Jacobian. */
MBD_API mbd_analysis *mbd_analysis_new(const mbd_model *m, mbd_err *err);
MBD_API void mbd_analysis_free(mbd_analysis *a);   /* NULL: nothing */
MBD_API const mbd_model *mbd_analysis_model(const mbd_analysis *a);
/* The number of section variables nv; -1 for NULL. */
MBD_API int mbd_analysis_nv(const mbd_analysis *a);

/* Options by name (values as text): those of mbd_state_set_option, and
 *   map_steps   steps per map (default 1)
 *   jacobian    "exact" (default), "forward", "central" (differences)
 *   fd_step     the difference step (0: automatic)
 *   max_iter    Newton iterations (default 30)
 *   tol         |Δv| for convergence (default 1e-12)
 *   fp_tol      |S(v) − v| for a fixed point (default 1e-8)
 *   threads     for sweep and basin (0: OpenMP's default)
 * MBD_ENAME for an unknown name, MBD_EINVAL for a bad value. */
MBD_API int mbd_analysis_set_option(mbd_analysis *a, const char *name, const char *value,
                                    mbd_err *err);
MBD_API int mbd_analysis_set_param(mbd_analysis *a, const char *name, double value, mbd_err *err);
MBD_API int mbd_analysis_get_param(const mbd_analysis *a, const char *name, double *value,
                                   mbd_err *err);

/* A cancel hook: fn(ctx) is polled after every accepted integrator step of
 * every run the analysis makes (step map, Jacobian, fixed point, stability,
 * sweep, basin); once it returns non-zero the call in progress stops and
 * returns MBD_ECANCEL ("mbd_analysis_fixedpoint: cancelled"), writing none
 * of its outputs (the guess v of a fixed point is left as it was; a sweep's
 * callback has seen only the points finished before).  fn must be cheap
 * (once per integrator step: 450 times per step of the compass walker at
 * dt = 1e-3) and, for a
 * sweep or a basin with threads, safe to call from several threads at once
 * (read a flag set by a signal handler, a clock).  fn NULL: no hook. */
typedef int (*mbd_cancel_fn)(void *ctx);
MBD_API int mbd_analysis_set_cancel(mbd_analysis *a, mbd_cancel_fn fn, void *ctx, mbd_err *err);

/* The model's own section point (its <initial> state's independent values). */
MBD_API int mbd_analysis_initial(mbd_analysis *a, double *v, size_t n, mbd_err *err);

typedef struct mbd_step_result {
  int outcome;             /* mbd_run_outcome: MBD_RUN_COMPLETED when S(v) is defined */
  double period;           /* time of the map's steps */
  double length;           /* distance between footholds over them */
} mbd_step_result;

/* sv = S(v) (n values each).  MBD_OK also when the walker falls: look at
 * r->outcome (r may be NULL); < 0 on numerical errors. */
MBD_API int mbd_analysis_step_map(mbd_analysis *a, const double *v, double *sv, size_t n,
                                  mbd_step_result *r, mbd_err *err);
/* J = ∂S/∂v at v (n × n column-major, the method of option "jacobian"). */
MBD_API int mbd_analysis_jacobian(mbd_analysis *a, const double *v, double *J, size_t n,
                                  mbd_err *err);

typedef struct mbd_fixedpoint_info {
  int converged;           /* Newton converged */
  int fixed;               /* |S(v) − v| <= fp_tol: the eigenvalues are a verdict */
  int stable;              /* every |eigenvalue| < 1 */
  int iterations;          /* Newton updates */
  double residual;         /* |S(v) − v| */
  double max_abs;          /* spectral radius of J */
  double period, length;   /* of the step from v */
} mbd_fixedpoint_info;

/* Newton–Raphson (the paper's eq 10) from the guess in v (out: the fixed
 * point); J (n × n column-major), re and im (n) of its eigenvalues at the
 * end; each of J, re, im, info may be NULL.  MBD_ENOCONV when Newton cannot
 * go on (the message says why). */
MBD_API int mbd_analysis_fixedpoint(mbd_analysis *a, double *v, size_t n, double *J, double *re,
                                    double *im, mbd_fixedpoint_info *info, mbd_err *err);
/* The same at v without iterating (info->fixed says whether v is one). */
MBD_API int mbd_analysis_stability(mbd_analysis *a, const double *v, size_t n, double *J,
                                   double *re, double *im, mbd_fixedpoint_info *info,
                                   mbd_err *err);
/* Eigenvalues of any n × n column-major matrix (LAPACK dgeev). */
MBD_API int mbd_eigenvalues(size_t n, const double *A, double *re, double *im, mbd_err *err);

/* Called after every point of a sweep: i of n, the parameter value, ok (a
 * fixed point was found), then v, re, im (nv each) and stable.  A non-zero
 * return stops the sweep. */
typedef int (*mbd_sweep_fn)(void *ctx, int i, int n, double param, int ok, const double *v,
                            const double *re, const double *im, int nv, int stable);
/* Follow the fixed point from the guess v (nv values at the first value)
 * along parameter `param` at npts equally spaced values from `from` to `to`
 * (continuation from the last solutions, libmbd's sweep).  *n_done (may be
 * NULL): the points computed.  The analysis' parameter is left unchanged. */
MBD_API int mbd_analysis_sweep(mbd_analysis *a, const char *param, double from, double to,
                               int npts, const double *v, size_t nv, mbd_sweep_fn f, void *ctx,
                               int *n_done, mbd_err *err);

/* The class of a basin cell. */
typedef enum {
  MBD_CELL_NOT_COMPUTED = 0, MBD_CELL_CONVERGED, MBD_CELL_FELL, MBD_CELL_OTHER_CYCLE,
  MBD_CELL_UNDECIDED, MBD_CELL_ERROR
} mbd_cell_class;
/* "not-computed", "converged", "fell", "other-cycle", "undecided", "error" */
MBD_API const char *mbd_cell_class_name(int cls);
/* Called after every cell (done of total, never concurrently); a non-zero
 * return stops the basin (the cells not computed stay NOT_COMPUTED). */
typedef int (*mbd_progress_fn)(void *ctx, long done, long total);

/* The basin of attraction of the fixed point vstar (nv values) on the slice
 * of section variables ix × iy: nx × ny cells over [x0, x1] × [y0, y1], the
 * other variables at vstar; each cell from its centre, at most `steps` maps
 * (<= 0: 30), converged within tol (<= 0: 1e-6).  cls[nx ny] receives the
 * classes row by row (cls[j nx + i]), maps[nx ny] (may be NULL) the maps
 * applied.  The integrator: dopri5 at tol / 100 unless option "method" or
 * "dt" was set.  progress may be NULL. */
MBD_API int mbd_analysis_basin(mbd_analysis *a, const double *vstar, size_t nv, int ix, double x0,
                               double x1, int nx, int iy, double y0, double y1, int ny, int steps,
                               double tol, int *cls, int *maps, mbd_progress_fn progress,
                               void *ctx, mbd_err *err);

#ifdef __cplusplus
}
#endif

#endif /* MBD_MBD_H */

/* Inside libmbd's own build tree (-DMBD_INTERNAL_API, set for the library,
 * mbd-run and the unit tests, never for users), this header also brings the
 * internal headers of every stage. */
#if defined(MBD_INTERNAL_API) && !defined(MBD_MBD_INTERNAL_H) && !defined(MBD_ERR_H_INCLUDING)
#define MBD_MBD_INTERNAL_H
#include "libmbd/util/err.h"
#include "libmbd/util/alloc.h"
#include "libmbd/sym/sym.h"
#include "libmbd/tape/tape.h"
#include "libmbd/xml/spec.h"
#include "libmbd/xml/xml.h"
#include "libmbd/compile/model.h"
#include "libmbd/linalg/la.h"
#include "libmbd/engine/engine.h"
#include "libmbd/integ/integ.h"
#include "libmbd/hybrid/hybrid.h"
#include "libmbd/gait/gait.h"
#include "libmbd/gait/basin.h"
#include "libmbd/gait/exact.h"
#include "libmbd/gait/robust.h"
#include "libmbd/engine/tangent.h"
#include "libmbd/gait/linear.h"
#include "libmbd/prov/prov.h"
#endif
