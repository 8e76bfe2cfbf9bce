/* libmbd/gait/linear.h — linearisation of the reduced vector field about a
 * steady motion (an equilibrium or a steady rolling motion): the analysis of
 * wheeled and rolling systems, `mbd-run linearize`.
 *
 * The state z = (q_s, qd_r) holds chosen coordinates s and chosen rates r
 * (indices into q).  Every other coordinate is either DEPENDENT — solved from
 * the active holonomic constraints g_rows(q) = 0 (mbd_project with a mask
 * that frees exactly those) — or HELD at its value at the linearisation
 * point (the cyclic coordinates, m->q_cyclic, and any the caller leaves
 * out); every other rate is either dependent (solved from the active
 * constraint rows D qd = 0) or held.  The reduced field is
 *     F(z) = (qd_s, qdd_r)
 * with q̈ from mbd_forward at the completed state.  Its Jacobian ∂F/∂z is
 * exact: the completion's implicit-function derivative
 *     δq_dep  = −D_dep⁻¹ D_ind δq_ind,
 *     δqd_dep = −D_dep⁻¹ (D_ind δqd_ind + ∂(D qd)/∂q δq)
 * (mbd_project_tangent_q / _qd), then the tangent of the forward dynamics
 * (mbd_forward_tangents), all through the model's tapes; no finite
 * differences.
 *
 * The point is the model's <initial> state with named assignments over it
 * ("phi=0.1, phi'=0, theta'=-5": values that are expressions of the
 * parameters), completed as a section point is (mbd_section_state: the
 * assigned values fixed, the rest from <initial>, solved on the active and
 * touching contacts of <initial>).  The active contacts are those of
 * <initial>.  Along a parameter the assignments and <initial> are evaluated
 * again at every value, and the roles (which variables are state, dependent
 * or held) are those chosen at the first value.
 *
 * Stability: with tol = zero_tol · max(1, max |λ|), an eigenvalue is
 * unstable when Re λ > tol, neutral when |Re λ| <= tol (zero by symmetry,
 * or a conservative system's oscillation), stable when Re λ < −tol; the
 * point is asymptotically stable only when every eigenvalue is stable, and
 * there is a verdict only at a steady point (|F(z)| <= steady_tol). */
#ifndef MBD_GAIT_LINEAR_H
#define MBD_GAIT_LINEAR_H

#include "libmbd/engine/tangent.h"

/* Roles of the state variables (indices into [q | qd]). */
typedef enum {
  MBD_LIN_HELD = 0,        /* kept at its value at the point */
  MBD_LIN_STATE,           /* a component of z */
  MBD_LIN_DEPENDENT,       /* solved from the active constraints */
  MBD_LIN_CYCLIC           /* held: nothing depends on it (m->q_cyclic) */
} mbd_lin_role;
const char *mbd_lin_role_name(mbd_lin_role r);   /* "held", "state", ... */

typedef enum {
  MBD_LIN_STABLE = 0,      /* every Re λ < −tol */
  MBD_LIN_NEUTRAL,         /* none > tol, some within tol of 0: not asymptotically stable */
  MBD_LIN_UNSTABLE         /* some Re λ > tol */
} mbd_lin_stability;
const char *mbd_lin_stability_name(mbd_lin_stability s);

typedef struct mbd_lin_opts {
  double zero_tol;         /* relative; default 1e-9 */
  double steady_tol;       /* |F(z)|_inf for a steady point; default 1e-8 */
  double param_tol;        /* crossings located to this (absolute, times
                            * max(1, |P|)); default 1e-12 */
} mbd_lin_opts;
void mbd_lin_opts_default(mbd_lin_opts *o);

typedef struct mbd_lin mbd_lin;

mbd_lin *mbd_lin_alloc(const mbd_model *m, const mbd_lin_opts *o, mbd_err *err);
void mbd_lin_free(mbd_lin *L);
/* The run state: the parameters live in mbd_lin_data(L)->p; after
 * mbd_lin_point the state is the point. */
mbd_data *mbd_lin_data(mbd_lin *L);

/* Parse the assignments "name=expr, name'=expr, ..." (NULL or "": none).
 * Names are coordinates or rates of the model, each at most once (else
 * MBD_ENAME naming it); an expression may use the parameters and pi
 * (MBD_ESYNTAX / MBD_ENAME with the column).  Does not evaluate. */
int mbd_lin_set_assign(mbd_lin *L, const char *text, mbd_err *err);

/* Evaluate the assignments at the current parameters and complete the
 * point (see above); a value that is not finite is MBD_ENONFINITE naming
 * it, a state that the constraints cannot take (or a foot inside the floor)
 * the error of mbd_section_state. */
int mbd_lin_point(mbd_lin *L, mbd_err *err);

/* Choose the roles at the current point.  coords: ns indices into q (ns < 0:
 * the default, every coordinate neither cyclic nor dependent); rates: nr
 * indices into q (nr < 0: the rates of the chosen coordinates); hold: 2 nq
 * flags (NULL: none) for variables that may not be dependent.  The dependent
 * coordinates are chosen among the others by complete pivoting on D; the
 * dependent rates among the rates of the dependent coordinates first, then
 * (velocity rows beyond the holonomic ones) also among the rates <initial>
 * does not give (so that a rate it gives, a wheel's rate that sets the
 * speed, stays held), then among every other rate.  A
 * chosen coordinate or rate that the active constraints fix given the
 * others already chosen is MBD_EINVAL naming it; a duplicate or a held
 * state variable too. */
int mbd_lin_choose(mbd_lin *L, int ns, const int *coords, int nr, const int *rates,
                   const unsigned char *hold, mbd_err *err);

int mbd_lin_dim(const mbd_lin *L);                 /* n = ns + nr */
int mbd_lin_ncoords(const mbd_lin *L);             /* ns */
/* z's components as indices into [q | qd] (n of them). */
const int *mbd_lin_state_index(const mbd_lin *L);
/* The role of every variable of [q | qd] (2 nq). */
const unsigned char *mbd_lin_roles(const mbd_lin *L);

/* z at the point (n). */
void mbd_lin_z(const mbd_lin *L, double *z);
/* F(z) (n values): z set into the point's state, completed, forward
 * dynamics.  Leaves the point in mbd_lin_data restored. */
int mbd_lin_field(mbd_lin *L, const double *z, double *F, mbd_err *err);

typedef struct mbd_lin_result {
  int n;
  const double *z, *F;     /* n each: the point and the field there */
  double residual;         /* max |F_i| */
  int steady;              /* residual <= steady_tol */
  const double *J;         /* n × n column-major: ∂F/∂z */
  const double *re, *im;   /* n eigenvalues, by descending real part (a
                            * complex pair: positive imaginary part first) */
  const double *vecs;      /* n × n right eigenvectors in that order, as
                            * dgeev (a pair: columns re, im), or NULL */
  double max_re;           /* largest real part */
  double tol;              /* the absolute tolerance on Re λ used */
  int n_unstable, n_neutral;
  mbd_lin_stability stability;   /* a verdict only when steady */
} mbd_lin_result;

/* At the current point with the chosen roles: F, J, eigenvalues
 * (eigenvectors when vectors != 0).  The arrays of res live in L until the
 * next call. */
int mbd_lin_eval(mbd_lin *L, int vectors, mbd_lin_result *res, mbd_err *err);

/* ---- along a parameter ---- */

typedef enum { MBD_LIN_CROSS_REAL = 0, MBD_LIN_CROSS_HOPF } mbd_lin_cross_kind;
const char *mbd_lin_cross_name(mbd_lin_cross_kind k);   /* "real", "hopf" */

typedef struct mbd_lin_crossing {
  mbd_lin_cross_kind kind;   /* a real eigenvalue (divergence, capsize-like)
                              * or a complex pair (Hopf, weave-like) */
  double param;              /* located value */
  double freq;               /* |Im λ| there (0 for a real one) */
  int index;                 /* between grid values index−1 and index */
  int to_unstable;           /* 1: Re λ becomes > 0 as the parameter goes
                              * from the value index−1 to index */
} mbd_lin_crossing;

/* Called after every grid value (re, im: n eigenvalues); non-zero stops. */
typedef int (*mbd_lin_observer)(void *ctx, int i, double param, const mbd_lin_result *res);

/* The parameter ip (index into d->p) at n_int + 1 equally spaced values from
 * a to b: the point (mbd_lin_point) and the eigenvalues at each (roles from
 * mbd_lin_choose at the first: call it after setting p[ip] = a and
 * mbd_lin_point, or let this do it with ns, coords, ... as for
 * mbd_lin_choose); re, im: (n_int + 1) × n values (may be NULL), stab:
 * n_int + 1 (may be NULL).  Where the number of unstable eigenvalues
 * changes between two values, each eigenvalue that crosses is located (the
 * sorted real part that changes sign, by Brent's method — bisection and
 * secant steps — to param_tol; where one side's real part is within tol of
 * 0, by bisection on the sign of Re λ − tol, which is exact to rounding for
 * a real pair that turns imaginary) and classified.  A real part that stays
 * within tol of 0 across the interval is neutral, not a crossing.  The
 * parameter is restored afterwards. */
int mbd_lin_param_run(mbd_lin *L, int ip, double a, double b, int n_int, int ns, const int *coords,
                      int nr, const int *rates, const unsigned char *hold, double *re, double *im,
                      unsigned char *stab, double *residual, mbd_lin_crossing *cross, int max_cross,
                      int *n_cross, mbd_lin_observer obs, void *ctx, mbd_err *err);

#endif
