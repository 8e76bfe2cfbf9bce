/* tests/bench/compass_alone.h — the honest baseline (issue 16 item 3): a
 * stand-alone, hand-written compass walker with round feet (Wisse & Schwab
 * 2005, Table 1) that shares NOTHING with libmbd — its own reduced equations
 * of motion in (φ1, φ2), its own heel-strike impact, its own RK4 and
 * Dormand–Prince 5(4) with dense output, its own event location, Newton
 * search and 3×3 eigenvalues.  It includes no libmbd header and links
 * against nothing but libm, so that what a new user would write for this one
 * walker is the yardstick of the generic engine (tests/bench/bench_alone.c).
 * Its correctness is checked against the engine on models/compass.xml by
 * tests/test_compass_alone.c (fixed point, eigenvalues, step maps).
 *
 * The state is y = (φ1, φ2, φ̇1, φ̇2) in the stance phase on foot 1; the
 * section is v = (φ1, φ̇1, φ̇2) just after heel strike, mirrored so that
 * leg 1 is the stance leg again (as the model's <section>). */
#ifndef MBD_TESTS_BENCH_COMPASS_ALONE_H
#define MBD_TESTS_BENCH_COMPASS_ALONE_H

enum { CA_RK4 = 0, CA_DOPRI = 1 };

/* step outcomes (ca_step_map) */
enum {
  CA_COMPLETED = 0,   /* heel strike of foot 2 with a proper impact */
  CA_FELL = 1,        /* the hip came down to l/2 */
  CA_LIFTOFF = 2,     /* the stance foot's normal force became negative */
  CA_STOPPED = 3,     /* the impulse would pull or the hind foot stays */
  CA_TIMEOUT = 4,     /* no heel strike within 10 s */
  CA_ERROR = 5        /* non-finite state or step-size underflow */
};

/* basin classes, in the order of libmbd's mbd_basin_class */
enum { CA_B_CONVERGED = 1, CA_B_FELL, CA_B_OTHER_CYCLE, CA_B_UNDECIDED, CA_B_ERROR };

typedef struct ca_walker {
  /* Table 1 and the quantities derived from it */
  double g, gamma, l, r, c, w, m, I;
  double L, gx, gy, M22;
  /* integrator */
  int method;
  double dt, rtol, atol, tmax;
  long nfev;
  /* integrator state of the last accepted step: [t0, t1], the dense-output
   * coefficients (DOPRI: CONTD5; RK4: cubic Hermite from y0, f0, y1, f1) */
  double t0, t1, k1[4], f1[4], dense[5][4], facold;
  int f1_ok;
} ca_walker;

/* Table 1, the integrator: CA_RK4 with step dt, or CA_DOPRI at rtol = atol */
void ca_init(ca_walker *w, int method, double dt, double tol);

/* (φ̈1, φ̈2) at y and, if lam_n, the normal force on foot 1 */
void ca_eom(const ca_walker *w, const double y[4], double acc[2], double *lam_n);

/* the step map: returns a CA_ outcome; sv, *period, *length on CA_COMPLETED */
int ca_step_map(ca_walker *w, const double v[3], double sv[3], double *period, double *length);

/* Newton–Raphson on S(v) − v with a forward-difference Jacobian (step
 * 1e-7 max(1, |v_j|)), step halving when a trial falls or the residual
 * grows, until |Δv| < tol.  v: guess in, fixed point out; J (column-major),
 * the eigenvalues of J.  Returns 0 when converged, 1 otherwise. */
int ca_fixedpoint(ca_walker *w, double v[3], double tol, int max_iter, double J[9],
                  double re[3], double im[3], int *iterations);

/* eigenvalues of a 3×3 matrix (column-major) from its characteristic cubic */
void ca_eig3(const double J[9], double re[3], double im[3]);

/* one basin cell as libmbd's mbd_basin_cell_run (tol, max period 4, cycle
 * separation 1e3 tol): returns a CA_B_ class, *steps the maps taken */
int ca_basin_cell(ca_walker *w, const double v0[3], const double vstar[3], int steps, double tol,
                  int *nsteps);

#endif
