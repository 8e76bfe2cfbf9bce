/* mbd-run/cmd_plot.c — `mbd-run plot`: the panels of the paper's Figure 4
 * (wse_fig.m) for any model: coordinates, rates, hip position, contact
 * forces, clearance (gaps) and energy against time, heel strikes marked.
 * Also the trajectory recorder shared with `mbd-run animate`. */
#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

#include "mbd-run/cli.h"
#include "mbd-run/plot.h"
#include "mbd-run/record.h"
#include "mbd-run/progress.h"

/* ---- options ---- */

int plot_cli_extract(int argc, char **argv, const char *cmd, plot_cli *pc)
{
  int k = 0;
  memset(pc, 0, sizeof *pc);
  for (int i = 0; i < argc; i++) {
    const char *a = argv[i];
    const char *names[2] = {"--format", "--slope-param"};
    const char **dst[2] = {&pc->format, &pc->slope_param};
    int hit = 0;
    if (strcmp(a, "--fixedpoint") == 0) {
      pc->fixedpoint = 1;
      continue;
    }
    for (int j = 0; j < 2; j++) {
      size_t n = strlen(names[j]);
      if (strncmp(a, names[j], n) == 0 && (a[n] == '\0' || a[n] == '=')) {
        if (a[n] == '=') *dst[j] = a + n + 1;
        else if (i + 1 < argc) *dst[j] = argv[++i];
        else {
          cli_error("%s: option '%s' needs a value", cmd, names[j]);
          return -1;
        }
        hit = 1;
      }
    }
    if (!hit) argv[k++] = argv[i];
  }
  argv[k] = NULL;
  return k;
}

int plot_joint_types(const char *path, const mbd_model *m, int *slide, char *slope, size_t slope_size)
{
  mbd_err err;
  mbd_spec *s = mbd_xml_load(path, &err);
  for (int i = 0; i < m->nq; i++) slide[i] = 0;
  if (slope && slope_size) slope[0] = '\0';
  if (!s) return -1;
  for (size_t b = 0; b < s->n_bodies; b++)
    for (size_t j = 0; j < s->bodies[b].n_joints; j++) {
      int iq = mbd_model_find_q(m, s->bodies[b].joints[j].name);
      if (iq >= 0) slide[iq] = s->bodies[b].joints[j].type == MBD_JOINT_SLIDE;
    }
  if (slope && slope_size && s->slope) {
    /* the slope is a parameter's name (possibly padded with blanks) */
    const char *p = s->slope;
    while (*p == ' ') p++;
    size_t n = strcspn(p, " ");
    if (n < slope_size) {
      memcpy(slope, p, n);
      slope[n] = '\0';
      if (p[n + strspn(p + n, " ")] != '\0' || mbd_model_find_p(m, slope) < 0) slope[0] = '\0';
    }
  }
  mbd_spec_free(s);
  return 0;
}

/* The legend name of every coordinate (labels: nq slots of size 64): its
 * name, and in a spatial model what it is along or about: a hinge about a
 * coordinate axis of the frame before it is a roll (x, the direction of
 * travel), a yaw (y, the slope normal) or a pitch (z, lateral), a slide
 * along one is downhill, normal or lateral; any other axis is given as its
 * text.  A planar model's labels are the names alone. */
static void coord_labels(const char *path, const mbd_model *m, char (*labels)[64])
{
  static const char *about[3] = {"roll", "yaw", "pitch"}, *along[3] = {"downhill", "normal", "lateral"};
  static const char xyz[3] = {'x', 'y', 'z'};
  mbd_err err;
  for (int i = 0; i < m->nq; i++) snprintf(labels[i], 64, "%s", m->q_names[i]);
  if (m->dim != 3) return;
  mbd_spec *s = mbd_xml_load(path, &err);
  if (!s) return;
  for (size_t b = 0; b < s->n_bodies; b++)
    for (size_t j = 0; j < s->bodies[b].n_joints; j++) {
      const mbd_spec_joint *jt = &s->bodies[b].joints[j];
      int iq = mbd_model_find_q(m, jt->name), hinge = jt->type != MBD_JOINT_SLIDE, k = -1, n1 = 0;
      if (iq < 0) continue;
      double v[3] = {0.0, 0.0, 1.0};   /* a hinge without an axis turns about z */
      int numeric = 1;
      for (int c = 0; c < 3 && jt->axis[0]; c++) {
        char *end;
        v[c] = jt->axis[c] ? strtod(jt->axis[c], &end) : 0.0;
        if (jt->axis[c] && (end == jt->axis[c] || strspn(end, " ") != strlen(end))) numeric = 0;
      }
      for (int c = 0; c < 3; c++)
        if (v[c] != 0.0) n1++, k = c;
      if (numeric && n1 == 1)
        snprintf(labels[iq], 64, "%s (%s %s%c: %s)", jt->name, hinge ? "about" : "along", v[k] < 0 ? "-" : "",
                 xyz[k], hinge ? about[k] : along[k]);
      else if (jt->axis[0])
        snprintf(labels[iq], 64, "%s (%s %s %s %s)", jt->name, hinge ? "about" : "along", jt->axis[0],
                 jt->axis[1] ? jt->axis[1] : "0", jt->axis[2] ? jt->axis[2] : "0");
    }
  mbd_spec_free(s);
}

/* ---- the recorder ---- */

/* drop every other group of rows: those whose group is not a multiple of
 * 2 stride */
static void trace_thin(plot_trace *tr)
{
  int k = 0;
  long st = 2 * tr->stride;
  for (int i = 0; i < tr->n; i++) {
    if (tr->gid[i] % st != 0) continue;
    if (k != i) {
      memcpy(tr->rows + (size_t)k * tr->ncol, tr->rows + (size_t)i * tr->ncol, (size_t)tr->ncol * sizeof(double));
      tr->gid[k] = tr->gid[i];
    }
    k++;
  }
  tr->n = k;
  tr->stride = st;
}

/* append the row tr->last (room for PLOT_TRACE_MAX_ROWS + 1 rows: the
 * last sample always fits) */
static int trace_append(plot_trace *tr, long g)
{
  if (tr->n == tr->cap) {
    int cap = tr->cap ? 2 * tr->cap : 4096;
    if (cap > PLOT_TRACE_MAX_ROWS + 1) cap = PLOT_TRACE_MAX_ROWS + 1;
    double *n = realloc(tr->rows, (size_t)cap * (size_t)tr->ncol * sizeof *n);
    if (!n) return -1;
    tr->rows = n;
    long *gi = realloc(tr->gid, (size_t)cap * sizeof *gi);
    if (!gi) return -1;
    tr->gid = gi;
    tr->cap = cap;
  }
  memcpy(tr->rows + (size_t)tr->n * tr->ncol, tr->last, (size_t)tr->ncol * sizeof(double));
  tr->gid[tr->n++] = g;
  return 0;
}

static int record(void *ctx, const mbd_model *m, const mbd_data *d, const mbd_event *ev)
{
  plot_trace *tr = ctx;
  if (ev && ev->kind == MBD_EV_IMPACT && ev->phase == 1) {
    tr->nev_total++;
    if (ev->is_step) {
      tr->steps_done++;
      if (tr->progress) cli_progress_update(tr->progress, tr->steps_done);
    }
    if (tr->nev < PLOT_TRACE_MAX_EVENTS) {
      if (tr->nev == tr->capev) {
        int cap = tr->capev ? 2 * tr->capev : 32;
        plot_event *n = realloc(tr->ev, (size_t)cap * sizeof *n);
        if (!n) {
          tr->oom = 1;
          return 1;
        }
        tr->ev = n;
        tr->capev = cap;
      }
      tr->ev[tr->nev].t = ev->t;
      tr->ev[tr->nev].contact = ev->contact;
      tr->ev[tr->nev].is_step = ev->is_step;
      tr->nev++;
    }
  }
  /* the samples at one time (before and after an event) are one group */
  if (tr->n_in == 0 || d->t != tr->t_in) tr->group++;
  tr->t_in = d->t;
  tr->n_in++;
  long g = tr->group - 1;
  double *r = tr->last;
  mbd_data *s = tr->scratch;
  mbd_data_copy_state(m, s, d);
  mbd_positions(m, s);
  mbd_aux(m, s);
  r[0] = d->t;
  for (int i = 0; i < m->nq; i++) {
    r[tr->col_q + i] = d->q[i];
    r[tr->col_qd + i] = d->qd[i];
  }
  for (int c = 0; c < m->nc; c++) {
    for (int k = 0; k < m->contacts[c].ncomp; k++)
      r[tr->col_f + m->contacts[c].comp0 + k] = d->active[c] ? d->lambda[m->contacts[c].comp0 + k] : NAN;
    r[tr->col_gap + c] = s->pos[m->contacts[c].comp0];
    r[tr->col_act + c] = d->active[c];
  }
  r[tr->col_ke] = s->aux[m->aux.kinetic];
  r[tr->col_pe] = s->aux[m->aux.potential];
  mbd_tape_eval(m->tape_draw, s->in, r + tr->col_draw, tr->draw_work);
  tr->last_kept = 0;
  if (g % tr->stride != 0) return 0;
  if (tr->n >= PLOT_TRACE_MAX_ROWS) {
    trace_thin(tr);
    if (g % tr->stride != 0) return 0;
  }
  if (trace_append(tr, g)) {
    tr->oom = 1;
    return 1;
  }
  tr->last_kept = 1;
  return 0;
}

void plot_trace_note(const plot_trace *tr)
{
  if (tr->stride > 1)
    printf("(memory bound: %d of the %ld samples kept, one time in %ld)\n", tr->n, tr->n_in, tr->stride);
  if (tr->nev_total > tr->nev) printf("(memory bound: the first %d of %ld impacts marked)\n", tr->nev, tr->nev_total);
}

void plot_trace_free(plot_trace *tr)
{
  free(tr->rows);
  free(tr->gid);
  free(tr->last);
  free(tr->ev);
  free(tr->draw_work);
  mbd_data_free(tr->scratch);
  memset(tr, 0, sizeof *tr);
}

int plot_trace_run(const cli_opts *o, const plot_cli *pc, mbd_model *m, plot_trace *tr,
                   mbd_sim_result *res, const char *label)
{
  mbd_err err;
  mbd_data *d = NULL;
  mbd_sim *sim = NULL;
  mbd_gait *g = NULL;
  cli_progress prog;
  int rc = 1;
  memset(tr, 0, sizeof *tr);
  tr->m = m;
  tr->col_q = 1;
  tr->col_qd = tr->col_q + m->nq;
  tr->col_f = tr->col_qd + m->nq;
  tr->col_gap = tr->col_f + m->ncomp;
  tr->col_ke = tr->col_gap + m->nc;
  tr->col_pe = tr->col_ke + 1;
  tr->col_draw = tr->col_pe + 1;
  tr->col_act = tr->col_draw + m->n_draw;
  tr->ncol = tr->col_act + m->nc;
  tr->steps_goal = o->steps;
  /* the draw tape's own work array (mbd_data's work is sized for the
   * dynamics, position, auxiliary and initial tapes) */
  size_t ws = mbd_tape_work_size(m->tape_draw);
  tr->draw_work = calloc(ws ? ws : 1, sizeof(double));
  tr->last = calloc((size_t)tr->ncol, sizeof(double));
  tr->stride = 1;
  if (!tr->draw_work || !tr->last) {
    cli_error("out of memory");
    return 1;
  }
  if (!(d = mbd_data_alloc(m, &err)) || !(tr->scratch = mbd_data_alloc(m, &err)) ||
      !(sim = mbd_sim_alloc(m, &o->gait.sim, &err))) {
    cli_error("%s", err.msg);
    goto done;
  }
  if (pc->fixedpoint) {
    double v[MBD_GAIT_MAX_NV];
    mbd_fp_result fr;
    if (!m->section.present) {
      cli_error("%s: --fixedpoint needs a model with a <section>", m->file);
      goto done;
    }
    if (!(g = mbd_gait_alloc(m, &o->gait, &err))) {
      cli_error("%s", err.msg);
      goto done;
    }
    int nv = mbd_gait_nv(g);
    if (o->have_vec) {
      if (cli_parse_vec(o->vec, nv, v, "--guess")) goto done;
    } else if (mbd_gait_initial_v(g, v, &err) != MBD_OK) {
      cli_error("%s", err.msg);
      goto done;
    }
    if (mbd_gait_fixedpoint(g, v, &fr, NULL, NULL, &err) != MBD_OK) {
      cli_error("%s", err.msg);
      goto done;
    }
    if (!fr.converged) {
      cli_error("%s: Newton-Raphson did not converge (|S(v)-v| = %.3e)", m->file, fr.residual);
      goto done;
    }
    if (mbd_section_state(m, d, nv, m->section.indep, v, &err) != MBD_OK) {
      cli_error("%s", err.msg);
      goto done;
    }
  } else if (mbd_initial_state(m, d, &err) != MBD_OK) {
    cli_error("%s", err.msg);
    goto done;
  }
  cli_progress_init(&prog, label, o->steps > 0 ? o->steps : 1);
  tr->progress = &prog;
  mbd_sim_set_observer(sim, record, tr);
  int src = mbd_sim_run(sim, d, o->steps, o->tmax > 0 ? o->tmax : INFINITY, res, &err);
  cli_progress_done(&prog);
  tr->progress = NULL;
  /* the end of the run is always drawn */
  if (!tr->oom && tr->n_in > 0 && !tr->last_kept && trace_append(tr, tr->group - 1)) tr->oom = 1;
  if (src != MBD_OK) {
    cli_error("%s", err.msg);
    goto done;
  }
  if (tr->oom) {
    cli_error("out of memory recording the trajectory");
    goto done;
  }
  rc = 0;
done:
  mbd_gait_free(g);
  mbd_sim_free(sim);
  mbd_data_free(d);
  return rc;
}

/* ---- the panels ---- */

typedef struct panels {
  const mbd_model *m;
  const plot_trace *tr;
  const double *rows;      /* the rows drawn (decimated) */
  int n;
  const int *slide;
  char (*label)[64];       /* legend name per coordinate (coord_labels) */
} panels;

/* the six panels of Figure 4; a spatial model adds the lateral motion and
 * the view from above (P_N3 panels) */
enum { P_ANGLES = 0, P_RATES, P_HIP, P_FORCES, P_GAPS, P_ENERGY, P_N, P_LATERAL = P_N, P_TOP, P_N3 };
static const char *panel_file[P_N3] = {"angles", "velocities", "hip", "forces", "clearance", "energy",
                                       "lateral", "top"};

static void mark_impacts(plot_axes *a, const plot_trace *tr)
{
  plot_style s = plot_style_dashed(7);
  s.width = 0.9;
  plot_style k = s;
  k.dash = PLOT_DOTTED;
  k.r = 0.55, k.g = 0.35, k.b = 0.1;
  for (int i = 0; i < tr->nev; i++) {
    if (tr->ev[i].is_step) plot_vline(a, tr->ev[i].t, s, "heel strike");
    else plot_vline(a, tr->ev[i].t, k, "impact (stop)");
  }
}

/* The bodies drawn as the walker's path: the root bodies (children of the
 * world) */
static int is_root(const mbd_model *m, int b) { return m->bodies[b].parent < 0; }

/* The feet drawn: those on the floor at some time of the run (a rimless
 * wheel's spokes that never touch are left out) */
static int on_floor(const panels *P, int c)
{
  if (!P->m->contacts[c].is_foot) return 0;
  for (int i = 0; i < P->n; i++)
    if (P->rows[(size_t)i * P->tr->ncol + P->tr->col_act + c] != 0.0) return 1;
  return 0;
}

/* A spatial model's lateral panels: "lateral" (the z of the root bodies'
 * origins and of the feet's contact points against time) and "top" (the
 * floor seen from above, x to the right and z down the page: the root
 * bodies' paths and each foot's track while it is on the floor, its
 * footholds marked). */
static void panel_spatial(plot_doc *doc, const panels *P, int which, double x, double y, double w, double h)
{
  const mbd_model *m = P->m;
  const plot_trace *tr = P->tr;
  const double *R = P->rows;
  /* from the 3D drawing: a body's origin x at ob + 12 b (z at + 2), a
   * contact point's x at oc + 11 c + 8 (z at + 10) */
  int nc = tr->ncol, n = P->n, col = 0, ob = tr->col_draw + m->draw3, oc = tr->col_draw + m->draw3_contacts;
  plot_axes a;
  char lab[96];
  double *track = malloc((size_t)(n > 0 ? n : 1) * 2 * sizeof *track), *tz = track ? track + n : NULL;
  if (which == P_LATERAL)
    plot_axes_init(&a, doc, x, y, w, h, "Lateral motion", "t [s]", "z [m] (lateral)");
  else
    plot_axes_init(&a, doc, x, y, w, h, "Seen from above: hip path and foot tracks", "x [m] (downhill)",
                   "z [m] (lateral)");
  for (int b = 0; b < m->nbody; b++) {
    if (!is_root(m, b)) continue;
    if (which == P_LATERAL) plot_axes_extend(&a, R, nc, R + ob + 12 * b + 2, nc, n);
    else plot_axes_extend(&a, R + ob + 12 * b, nc, R + ob + 12 * b + 2, nc, n);
  }
  for (int c = 0; c < m->nc; c++) {
    if (!on_floor(P, c)) continue;
    if (which == P_LATERAL) {
      plot_axes_extend(&a, R, nc, R + oc + 11 * c + 10, nc, n);
      continue;
    }
    for (int i = 0; i < n; i++)
      if (R[(size_t)i * nc + tr->col_act + c] != 0.0)
        plot_axes_extend_xy(&a, R[(size_t)i * nc + oc + 11 * c + 8], R[(size_t)i * nc + oc + 11 * c + 10]);
  }
  if (which == P_LATERAL) {
    plot_axes_extend_xy(&a, NAN, 0.0);
    if (n > 0) plot_axes_set_x(&a, R[0], R[(size_t)(n - 1) * nc] > R[0] ? R[(size_t)(n - 1) * nc] : R[0] + 1);
  } else {
    /* a margin of 4% of the larger span: footholds on the edge are seen whole */
    double mx = 0.04 * fmax(fmax(a.xmax - a.xmin, a.ymax - a.ymin), 1e-3);
    if (a.have_x && a.have_y) {
      plot_axes_extend_xy(&a, a.xmin - mx, a.ymin - mx);
      plot_axes_extend_xy(&a, a.xmax + mx, a.ymax + mx);
    }
    a.equal = 1;
    a.flip_y = 1;
  }
  plot_axes_begin(&a);
  if (which == P_LATERAL) {
    plot_style z = plot_style_color(7);
    z.width = 0.6;
    plot_hline(&a, 0, z, NULL);
    mark_impacts(&a, tr);
  }
  for (int b = 0; b < m->nbody; b++) {
    if (!is_root(m, b)) continue;
    snprintf(lab, sizeof lab, which == P_LATERAL ? "%s z" : "%s path", m->bodies[b].name);
    if (which == P_LATERAL) plot_line(&a, R, nc, R + ob + 12 * b + 2, nc, n, plot_style_color(col++), lab);
    else plot_line(&a, R + ob + 12 * b, nc, R + ob + 12 * b + 2, nc, n, plot_style_color(col++), lab);
  }
  for (int c = 0; c < m->nc; c++) {
    if (!on_floor(P, c)) continue;
    plot_style s = plot_style_color(col++);
    if (which == P_LATERAL) {
      snprintf(lab, sizeof lab, "%s z", m->contacts[c].name);
      s.width = 0.9;
      plot_line(&a, R, nc, R + oc + 11 * c + 10, nc, n, s, lab);
      continue;
    }
    if (!track) break;
    /* the track while on the floor (NaN breaks it in the air), then the
     * footholds: where each stance begins */
    for (int i = 0; i < n; i++) {
      const double *r = R + (size_t)i * nc;
      int on = r[tr->col_act + c] != 0.0;
      track[i] = on ? r[oc + 11 * c + 8] : NAN;
      tz[i] = on ? r[oc + 11 * c + 10] : NAN;
    }
    plot_line(&a, track, 1, tz, 1, n, s, NULL);
    for (int i = n - 1; i >= 0; i--)
      if (!isnan(track[i]) && i > 0 && !isnan(track[i - 1])) track[i] = NAN;
    plot_style f = s;
    f.width = 0;
    f.marker = PLOT_MARK_CIRCLE;
    f.marker_size = 3;
    plot_line(&a, track, 1, tz, 1, n, f, NULL);
    /* the legend: the track's line with the foothold's marker */
    s.marker = f.marker;
    s.marker_size = f.marker_size;
    snprintf(lab, sizeof lab, "%s track", m->contacts[c].name);
    plot_legend_add(&a, s, lab);
  }
  plot_axes_end(&a);
  free(track);
}

static void panel(plot_doc *doc, const panels *P, int which, double x, double y, double w, double h)
{
  const mbd_model *m = P->m;
  const plot_trace *tr = P->tr;
  const double *R = P->rows, *T = R;
  int nc = tr->ncol, n = P->n;
  plot_axes a;
  char lab[96];
  if (which >= P_N) {
    panel_spatial(doc, P, which, x, y, w, h);
    return;
  }
  static const char *titles[P_N] = {"Coordinates (angles)", "Angular velocities", "Hip position",
                                    "Contact forces", "Clearance (normal gaps)", "Energy"};
  static const char *ylabels[P_N] = {"angle [rad]", "angular velocity [rad/s]", "position [m]",
                                     "force [N]", "gap [m]", "energy [J]"};
  /* a stop on a hinge: its gap is an angle and its force a torque */
  const char *ylabel = ylabels[which];
  int n_stop = 0;
  for (int c = 0; c < m->nc; c++) n_stop += m->contacts[c].angular;
  if (which == P_FORCES && n_stop)
    ylabel = n_stop == m->nc ? "torque [N m]" : "force [N], stop torque [N m]";
  if (which == P_GAPS && n_stop) ylabel = n_stop == m->nc ? "gap [rad]" : "gap [m], stop gap [rad]";
  plot_axes_init(&a, doc, x, y, w, h, titles[which], "t [s]", ylabel);
  /* ranges */
  for (int i = 0; i < m->nq; i++) {
    if (which == P_ANGLES && !P->slide[i]) plot_axes_extend(&a, T, nc, R + tr->col_q + i, nc, n);
    if (which == P_RATES && !P->slide[i]) plot_axes_extend(&a, T, nc, R + tr->col_qd + i, nc, n);
    if (which == P_HIP && P->slide[i]) plot_axes_extend(&a, T, nc, R + tr->col_q + i, nc, n);
  }
  if (which == P_FORCES) {
    for (int k = 0; k < m->ncomp; k++) plot_axes_extend(&a, T, nc, R + tr->col_f + k, nc, n);
    plot_axes_extend_xy(&a, NAN, 0.0);
  }
  if (which == P_GAPS) {
    for (int c = 0; c < m->nc; c++) plot_axes_extend(&a, T, nc, R + tr->col_gap + c, nc, n);
    plot_axes_extend_xy(&a, NAN, 0.0);
  }
  if (which == P_ENERGY) {
    plot_axes_extend(&a, T, nc, R + tr->col_ke, nc, n);
    plot_axes_extend(&a, T, nc, R + tr->col_pe, nc, n);
    for (int i = 0; i < n; i++)
      plot_axes_extend_xy(&a, NAN, R[(size_t)i * nc + tr->col_ke] + R[(size_t)i * nc + tr->col_pe]);
    plot_axes_extend_xy(&a, NAN, 0.0);
  }
  if (n > 0) plot_axes_set_x(&a, T[0], T[(size_t)(n - 1) * nc] > T[0] ? T[(size_t)(n - 1) * nc] : T[0] + 1);
  plot_axes_begin(&a);
  mark_impacts(&a, tr);
  int col = 0;
  if (which == P_ANGLES || which == P_RATES || which == P_HIP) {
    for (int i = 0; i < m->nq; i++) {
      int want = which == P_HIP ? P->slide[i] : !P->slide[i];
      if (!want) continue;
      if (which == P_RATES) {
        /* the rate's name before the axis: "phi' (about x: roll)" */
        size_t l = strlen(m->q_names[i]), ll = strlen(P->label[i]);
        snprintf(lab, sizeof lab, "%s'%s", m->q_names[i], P->label[i] + (l < ll ? l : ll));
      } else {
        snprintf(lab, sizeof lab, "%s", P->label[i]);
      }
      plot_line(&a, T, nc, R + (which == P_RATES ? tr->col_qd : tr->col_q) + i, nc, n, plot_style_color(col++), lab);
    }
  } else if (which == P_FORCES) {
    plot_style z = plot_style_color(7);
    z.width = 0.6;
    plot_hline(&a, 0, z, NULL);
    for (int c = 0; c < m->nc; c++) {
      const mbd_contact *ct = &m->contacts[c];
      if (ct->angular) snprintf(lab, sizeof lab, "%s torque [N m]", ct->name);
      else snprintf(lab, sizeof lab, "%s normal", ct->name);
      plot_line(&a, T, nc, R + tr->col_f + ct->comp0, nc, n, plot_style_color(c), lab);
      if (ct->ncomp == 2) {
        snprintf(lab, sizeof lab, "%s tangential", ct->name);
        plot_line(&a, T, nc, R + tr->col_f + ct->comp0 + 1, nc, n, plot_style_dashed(c), lab);
      } else if (ct->ncomp == 3) {
        /* a spatial foot: no slip along x (downhill) and z (lateral) */
        plot_style zs = plot_style_dashed(c);
        zs.dash = PLOT_DOTTED;
        snprintf(lab, sizeof lab, "%s tangential x", ct->name);
        plot_line(&a, T, nc, R + tr->col_f + ct->comp0 + 1, nc, n, plot_style_dashed(c), lab);
        snprintf(lab, sizeof lab, "%s tangential z", ct->name);
        plot_line(&a, T, nc, R + tr->col_f + ct->comp0 + 2, nc, n, zs, lab);
      }
    }
  } else if (which == P_GAPS) {
    plot_style z = plot_style_color(7);
    z.width = 0.6;
    plot_hline(&a, 0, z, NULL);
    for (int c = 0; c < m->nc; c++) {
      /* the axis says m; a stop's gap (an angle) is marked in its legend */
      snprintf(lab, sizeof lab, "%s%s", m->contacts[c].name, m->contacts[c].angular ? " [rad]" : "");
      plot_line(&a, T, nc, R + tr->col_gap + c, nc, n, plot_style_color(c), lab);
    }
  } else if (which == P_ENERGY) {
    double *tot = malloc((size_t)(n > 0 ? n : 1) * sizeof *tot);
    plot_line(&a, T, nc, R + tr->col_ke, nc, n, plot_style_color(0), "kinetic");
    plot_line(&a, T, nc, R + tr->col_pe, nc, n, plot_style_color(1), "potential");
    if (tot) {
      for (int i = 0; i < n; i++) tot[i] = R[(size_t)i * nc + tr->col_ke] + R[(size_t)i * nc + tr->col_pe];
      plot_line(&a, T, nc, tot, 1, n, plot_style_color(2), "total");
      free(tot);
    }
  }
  plot_axes_end(&a);
}

/* The friction need |F_t|/F_n of every foot over the run (friction.EXT, a
 * panel of its own): from the force columns of the rows, a gap where the
 * foot is not enforced or its need is unbounded (F_n <= 0); mu as a dotted
 * line where the foot has one.  Returns -1 when there is nothing to draw
 * (no foot with a tangential force) or out of memory. */
static int panel_friction(plot_doc *doc, const panels *P, const double *mu, double x, double y, double w,
                          double h)
{
  const mbd_model *m = P->m;
  const plot_trace *tr = P->tr;
  const double *R = P->rows;
  int nc = tr->ncol, n = P->n, k = 0;
  double *r = malloc((size_t)(n > 0 ? n : 1) * (size_t)(m->nc + 1) * sizeof *r);
  char lab[96];
  plot_axes a;
  if (!r) return -1;
  plot_axes_init(&a, doc, x, y, w, h, "Friction need", "t [s]", "|F_t| / F_n");
  for (int c = 0; c < m->nc; c++) {
    const mbd_contact *ct = &m->contacts[c];
    double *rc = r + (size_t)c * (size_t)n;
    if (ct->ncomp < 2) continue;
    k++;
    for (int i = 0; i < n; i++) {
      const double *f = R + (size_t)i * nc + tr->col_f + ct->comp0;
      double ft = 0.0;
      for (int j = 1; j < ct->ncomp; j++) ft = hypot(ft, f[j]);
      rc[i] = f[0] > 0.0 ? ft / f[0] : NAN;   /* NaN: not enforced (the trace's NaN) or unbounded */
    }
    plot_axes_extend(&a, R, nc, rc, 1, n);
    if (isfinite(mu[c])) plot_axes_extend_xy(&a, NAN, mu[c]);
  }
  plot_axes_extend_xy(&a, NAN, 0.0);
  if (k == 0) {
    free(r);
    return -1;
  }
  if (n > 0) plot_axes_set_x(&a, R[0], R[(size_t)(n - 1) * nc] > R[0] ? R[(size_t)(n - 1) * nc] : R[0] + 1);
  plot_axes_begin(&a);
  mark_impacts(&a, tr);
  for (int c = 0; c < m->nc; c++) {
    const mbd_contact *ct = &m->contacts[c];
    if (ct->ncomp < 2) continue;
    plot_line(&a, R, nc, r + (size_t)c * (size_t)n, 1, n, plot_style_color(c), ct->name);
    if (isfinite(mu[c])) {
      plot_style s = plot_style_color(c);
      s.dash = PLOT_DOTTED;
      snprintf(lab, sizeof lab, "%s mu", ct->name);
      plot_hline(&a, mu[c], s, lab);
    }
  }
  plot_axes_end(&a);
  free(r);
  return 0;
}

/* keep at most ~max rows, always the rows at events (before and after) and
 * the last one */
static double *decimate(const plot_trace *tr, int max, int *nout)
{
  int nc = tr->ncol, k = tr->n > max ? (tr->n + max - 1) / max : 1, n = 0;
  double *out = malloc((size_t)(tr->n > 0 ? tr->n : 1) * (size_t)nc * sizeof *out);
  if (!out) return NULL;
  for (int i = 0; i < tr->n; i++) {
    const double *r = tr->rows + (size_t)i * nc;
    int keep = (i % k) == 0 || i == tr->n - 1;
    if (!keep && i + 1 < tr->n && tr->rows[(size_t)(i + 1) * nc] == r[0]) keep = 1;
    if (!keep && i > 0 && tr->rows[(size_t)(i - 1) * nc] == r[0]) keep = 1;
    if (keep) memcpy(out + (size_t)n++ * nc, r, (size_t)nc * sizeof *out);
  }
  *nout = n;
  return out;
}

static int ensure_dir(const char *dir)
{
  struct stat st;
  if (stat(dir, &st) == 0) {
    if (S_ISDIR(st.st_mode)) return 0;
    cli_error("plot: --out %s: not a directory", dir);
    return -1;
  }
  if (mkdir(dir, 0777) != 0) {
    cli_error("plot: --out %s: cannot create the directory: %s", dir, strerror(errno));
    return -1;
  }
  return 0;
}

int cmd_plot(int argc, char **argv)
{
  cli_opts o;
  int load_rc;
  plot_cli pc;
  plot_format fmt = PLOT_SVG;
  mbd_model *m = NULL;
  plot_trace tr = {0};
  mbd_sim_result res;
  double *rows = NULL;
  int *slide = NULL, rc = 1;
  char (*label)[64] = NULL;
  char path[4096], title[256], oname[600], dname[256];
  cli_record rec;
  cli_record_init(&rec, "plot");
  argc = plot_cli_extract(argc, argv, "plot", &pc);
  if (argc < 0) return 2;
  if (pc.slope_param) {
    cli_error("plot: unknown option '--slope-param' (see mbd-run --help)");
    return 2;
  }
  if (pc.format && plot_format_parse(pc.format, &fmt)) {
    cli_error("plot: --format %s: expected svg, png or pdf", pc.format);
    return 2;
  }
  if (cli_parse(argc, argv, "plot", "set method dt tol steps tmax out guess jacobian map-steps max-iter", &o))
    return 2;
  if (o.steps < 0) o.steps = 4;
  const char *dir = o.out ? o.out : ".";
  if (plot_ready()) return 1;   /* before the work */
  if (!(m = cli_load_status(&o, &load_rc))) return load_rc;
  if (cli_record_opts(&rec, "plot", m, &o, pc.fixedpoint)) goto done;
  cli_record_add(&rec, "start", "%s", pc.fixedpoint ? "fixedpoint" : "initial");
  if (!(slide = calloc((size_t)m->nq + 1, sizeof *slide))) goto done;
  plot_joint_types(cli_model_path(&o), m, slide, NULL, 0);
  if (!(label = calloc((size_t)m->nq + 1, sizeof *label))) goto done;
  coord_labels(cli_model_path(&o), m, label);
  if (plot_trace_run(&o, &pc, m, &tr, &res, "plot: simulating")) goto done;
  int n = 0;
  if (!(rows = decimate(&tr, 400, &n))) {
    cli_error("out of memory");
    goto done;
  }
  if (ensure_dir(dir)) goto done;
  panels P = {m, &tr, rows, n, slide, label};
  const double pw = 560, ph = 300;
  /* a spatial model has the lateral and top panels too */
  int np = m->dim == 3 && m->draw3 >= 0 ? P_N3 : P_N;
  /* one file per panel, then all of them in one page (the paper's Figure 4) */
  for (int p = 0; p <= np; p++) {
    snprintf(path, sizeof path, "%s/%s.%s", dir, p < np ? panel_file[p] : "walk", plot_format_ext(fmt));
    plot_doc *doc = p < np ? plot_doc_open(path, fmt, pw, ph) : plot_doc_open(path, fmt, 2 * pw, (np / 2) * ph);
    if (!doc) goto done;
    /* rerun finds it as DIR/NAME under the base name of --out DIR */
    cli_record_output(dir, dname, sizeof dname);
    cli_record_output(path, oname, sizeof oname);
    {
      char full[900];
      snprintf(full, sizeof full, "%s/%s", dname, oname);
      plot_doc_output(doc, full);
    }
    snprintf(title, sizeof title, "%s: %s", m->name, p < np ? panel_file[p] : "walking cycle");
    plot_doc_title(doc, title);
    if (p < np) panel(doc, &P, p, 0, 0, pw, ph);
    else
      for (int q = 0; q < np; q++) panel(doc, &P, q, (q % 2) * pw, (q / 2) * ph, pw, ph);
    if (plot_doc_close(doc, 1)) goto done;
    printf("%s\n", path);
  }
  {
    /* the friction need of the feet, a panel of its own */
    double *mu = calloc((size_t)m->nc + 1, sizeof *mu);
    mbd_err perr;
    mbd_data *pd = mu ? mbd_data_alloc(m, &perr) : NULL;
    int drawn = -1;
    if (!pd) {
      free(mu);
      cli_error("out of memory");
      goto done;
    }
    if (mbd_initial_state(m, pd, &perr) == MBD_OK) {   /* the run's parameters (--set) */
      mbd_aux(m, pd);
      for (int c = 0; c < m->nc; c++)
        mu[c] = m->contacts[c].mu >= 0 ? pd->aux[m->aux.mu + m->contacts[c].mu] : INFINITY;
    }
    mbd_data_free(pd);
    snprintf(path, sizeof path, "%s/friction.%s", dir, plot_format_ext(fmt));
    plot_doc *doc = plot_doc_open(path, fmt, pw, ph);
    if (!doc) {
      free(mu);
      goto done;
    }
    cli_record_output(path, oname, sizeof oname);
    {
      char full[900];
      snprintf(full, sizeof full, "%s/%s", dname, oname);
      plot_doc_output(doc, full);
    }
    snprintf(title, sizeof title, "%s: friction need", m->name);
    plot_doc_title(doc, title);
    drawn = panel_friction(doc, &P, mu, 0, 0, pw, ph);
    free(mu);
    if (plot_doc_close(doc, drawn == 0)) goto done;
    if (drawn == 0) printf("%s\n", path);
  }
  const char *outcome = mbd_outcome_name(res.outcome);
  if (res.outcome == MBD_OUT_FAIL && res.fail >= 0) outcome = m->fail_names[res.fail];
  if ((res.outcome == MBD_OUT_SLIP || res.outcome == MBD_OUT_LOST_CONTACT) && res.fail >= 0 && res.fail < m->nc) {
    snprintf(title, sizeof title, "%s of %s", mbd_outcome_name(res.outcome), m->contacts[res.fail].name);
    outcome = title;
  }
  printf("%s: %s at t = %.6f s after %d steps (%ld samples)\n", m->name, outcome,
          res.t, res.steps, tr.n_in);
  plot_trace_note(&tr);
  /* the panels are drawn whatever the outcome; a run that ends before the
   * steps asked for exits 3, as simulate */
  rc = res.outcome == MBD_OUT_COMPLETED ? 0 : 3;
done:
  cli_record_free(&rec);
  free(rows);
  free(slide);
  free(label);
  plot_trace_free(&tr);
  mbd_model_free(m);
  return rc;
}
