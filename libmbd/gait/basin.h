/* libmbd/gait/basin.h — basins of attraction of a fixed point of the step
 * map S on a 2D slice of the Poincaré section.
 *
 * The slice: x = independent section variable ix over [x0, x1] in nx cells,
 * y = variable iy over [y0, y1] in ny cells; the other independent variables
 * are held at the fixed point v*.  Each cell is started at its CENTRE,
 *   x_i = x0 + (i + 1/2)(x1 − x0)/nx,   y_j = y0 + (j + 1/2)(y1 − y0)/ny,
 * and iterated v_{k+1} = S(v_k) for at most `steps` maps.  It is then
 *   CONVERGED    |v_k − v*|∞ < tol for some k ≤ steps (k = 0 allowed);
 *   FELL         a map did not complete: a fail condition of the model
 *                (fail = its index), lost contact (fail = the contact),
 *                stopped (an impact left no motion, the wrong foot struck, or
 *                the step ended in another contact state; fail = the
 *                contact, or −1), or timeout;
 *   OTHER_CYCLE  |v_k − v_{k−p}|∞ < tol for a period p ≤ max_period (the
 *                smallest such p) while |v_k − v*|∞ ≥ cycle_sep: the iterates
 *                settled on another fixed point or a p-cycle;
 *   UNDECIDED    none of these within `steps` maps;
 *   ERROR        a numerical failure of the map (e.g. the state at the
 *                section cannot be completed; fail = the error code).
 * Cells are stored row by row: cells[j * nx + i].  `steps` of a cell is the
 * number of maps applied, including the one that fell; for UNDECIDED it is
 * the limit.
 *
 * The cells are computed in parallel (OpenMP, dynamic schedule over cells),
 * one mbd_gait per thread; every cell is independent and deterministic, so
 * the result does not depend on the thread count or the order.  Cells whose
 * class is not NOT_COMPUTED on entry are kept as they are (resume). */
#ifndef MBD_GAIT_BASIN_H
#define MBD_GAIT_BASIN_H

#include <signal.h>
#include <stddef.h>

#include "libmbd/gait/gait.h"

typedef enum {
  MBD_BASIN_NOT_COMPUTED = 0,
  MBD_BASIN_CONVERGED,
  MBD_BASIN_FELL,
  MBD_BASIN_OTHER_CYCLE,
  MBD_BASIN_UNDECIDED,
  MBD_BASIN_ERROR
} mbd_basin_class;

/* "not-computed", "converged", "fell", "other-cycle", "undecided", "error" */
const char *mbd_basin_class_name(mbd_basin_class c);
/* The class of a name as above; −1 if none. */
int mbd_basin_class_parse(const char *name);

typedef struct mbd_basin_cell {
  int cls;                 /* mbd_basin_class */
  int outcome;             /* FELL: the mbd_outcome; ERROR: MBD_OUT_ERROR; else COMPLETED
                              (NOT_COMPUTED: 0) */
  int fail;                /* see above; −1 when none */
  int steps;               /* maps applied */
  int period;              /* OTHER_CYCLE: p; else 0 */
} mbd_basin_cell;

typedef struct mbd_basin_spec {
  int ix, iy;              /* indices into the section's independent variables */
  double x0, x1, y0, y1;   /* ranges (x0 > x1 allowed: the axis runs backwards) */
  int nx, ny;              /* cells (>= 1 each) */
  int steps;               /* map limit per cell (default 30) */
  double tol;              /* convergence / cycle tolerance, max norm (default 1e-6) */
  int max_period;          /* longest other cycle detected (default 4, at most 16) */
  double cycle_sep;        /* a cycle nearer than this to v* is not "other"
                              (default 0: 1000 tol) */
  int threads;             /* 0: the OpenMP default (OMP_NUM_THREADS) */
} mbd_basin_spec;

void mbd_basin_spec_default(mbd_basin_spec *s);
/* The integrator for the cells when the user chose none: Dormand–Prince
 * with rtol = atol = tol / 100 (clamped to [1e-12, 1e-8]), so that the
 * integration error of a map stays well below the basin tolerance — a basin
 * needs the class of a cell, not the paper's RK4 at dt = 1e-3, and this is
 * 3–5 times cheaper per map.  v* itself should come from the model's usual
 * (tighter) settings; the map's own fixed point is then within the
 * integration error of it. */
void mbd_basin_integrator_default(mbd_sim_opts *o, double tol);
double mbd_basin_x(const mbd_basin_spec *s, int i);   /* cell centre of column i */
double mbd_basin_y(const mbd_basin_spec *s, int j);   /* cell centre of row j */

/* Called after every cell with the cells done so far (those kept from a
 * resume included) out of nx·ny; calls are serialised (never concurrent) but
 * may come from any thread.  A non-zero return stops as a cancel does. */
typedef int (*mbd_basin_progress)(void *ctx, long done, long total);

/* Compute the basin.  m the model; o the map options (NULL: defaults); p the
 * parameter values to use (m->np of them, e.g. mbd_gait_data(g)->p of the
 * caller's gait; NULL: the model's defaults); vstar the fixed point (nv
 * values).  cells[nx·ny]: zero them (NOT_COMPUTED) for a fresh basin.
 * cancel (may be NULL) is checked before every cell: once it is non-zero no
 * new cell is started, the cells being computed are finished, and the rest
 * stay NOT_COMPUTED.  Returns MBD_OK — also when cancelled: look at the
 * cells, or at *n_done (may be NULL: cells computed or kept) — or an error
 * for bad arguments or memory.  Numerical failures of single cells are
 * ERROR cells, not errors of the call. */
int mbd_basin(const mbd_model *m, const mbd_gait_opts *o, const double *p, const double *vstar,
              const mbd_basin_spec *s, mbd_basin_cell *cells, mbd_basin_progress progress,
              void *ctx, volatile sig_atomic_t *cancel, long *n_done, mbd_err *err);

/* One cell from v (nv values; v is not changed), with gait g. */
int mbd_basin_cell_run(mbd_gait *g, const double *v, const double *vstar,
                       const mbd_basin_spec *s, mbd_basin_cell *c);

/* The "fail" label of a cell, as the CSV of `mbd-run basin` writes it:
 * FELL: the fail condition's name, "lost-contact:CONTACT", "stopped",
 * "stopped:CONTACT" or "timeout"; OTHER_CYCLE: "period-P"; ERROR: the code's
 * name ("MBD_ENOCONV"); otherwise "".  Returns buf. */
const char *mbd_basin_fail_label(const mbd_model *m, const mbd_basin_cell *c, char *buf,
                                 size_t size);
/* The inverse: a cell from its class name, fail label and steps; MBD_EINVAL
 * (with a message) when they do not fit the model. */
int mbd_basin_cell_parse(const mbd_model *m, const char *cls, const char *fail, int steps,
                         mbd_basin_cell *c, mbd_err *err);

#endif
