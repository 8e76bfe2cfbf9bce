/* mbd-run/cmd_mfpt.c — `mbd-run mfpt`: how long does the walker last on
 * rough ground?  The mean first-passage time (expected steps to a fall) on
 * floors with heights N(0, σ²) per step, by Monte Carlo and by a Markov
 * chain on a mesh of the section (libmbd/gait/mfpt.h), at one σ or along a
 * list of them, with --plot the MFPT against σ on a log scale.
 *
 * --method here is the estimate (mc, markov, both); the integrator of the
 * maps is --integrator rk4|dopri (default: Dormand–Prince at rtol = atol =
 * 1e-10; the fixed point v* is found with the model's own settings).  The
 * chain's mesh is laid around the section states a pilot Monte Carlo run
 * (--pilot walkers, the same seed) visits: along the section variables
 * (--mesh axis, the default) or their principal axes (--mesh pca), over
 * their range by their quantiles (or --span standard deviations each way),
 * --cells vertices an axis, --heights slices of the height distribution;
 * --boundary map (default: one more map where a cell's corners disagree on
 * the next fall) or spread, --outside clamp (default) or leave, --interp
 * multilinear (default) or simplex: the chain's discretisation (mfpt.h).
 *
 * Built with ./configure --with-mpi and started by mpirun, the walkers (in
 * blocks of 64) and the chain's states are distributed over the ranks and
 * gathered to every rank (mpi.h), which sums them in the serial order: the
 * output is the serial one byte for byte.  Rank 0 prints and writes. */
#include <errno.h>
#include <inttypes.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "libmbd/gait/basin.h"
#include "libmbd/gait/mfpt.h"
#include "mbd-run/cli.h"
#include "mbd-run/plot.h"
#include "mbd-run/progress.h"
#include "mbd-run/record.h"

#include "mbd-run/mpi.h"

#define MFPT_CMD "mfpt"
#define MFPT_MAX_SIGMA 1000
#define EXACT_DEFAULT 1
#define MFPT_PILOT_STEPS 100   /* a pilot walk's longest: enough to visit the states that matter */

enum { M_MC = 1, M_CHAIN = 2 };

typedef struct mfpt_opts {
  const char *sigma_text;
  double sigma[MFPT_MAX_SIGMA];
  int n_sigma;
  int method;               /* M_MC | M_CHAIN */
  const char *method_text;
  long walkers;
  int max_steps;
  uint64_t seed;
  int threads;
  int pca;
  int cells, heights;
  int exact;                /* steps from v* exact before the chain takes over */
  int boundary;             /* MBD_MFPT_BOUNDARY_MAP (default) or _SPREAD */
  int simplex;              /* --interp simplex (1) or multilinear (0) */
  int clamp;                /* --outside clamp (1) or leave (0) */
  double span;
  long pilot;
  const char *integrator;   /* --integrator, passed to cli_parse as --method */
  const char *plot;
} mfpt_opts;

/* one σ */
typedef struct mfpt_point {
  double sigma;
  mbd_mfpt_mc_result mc;
  mbd_mfpt_mc_result pilot;
  mbd_mfpt_mesh mesh;
  mbd_mfpt_chain_result ch;
  int have_mc, have_ch;
} mfpt_point;

static int bad(const char *opt, const char *val, const char *what)
{
  cli_error(MFPT_CMD ": %s %s: %s", opt, val, what);
  return 2;
}

static int get_long(const char *opt, const char *val, long lo, long hi, long *x)
{
  char *end;
  errno = 0;
  long v = strtol(val, &end, 10);
  if (end == val || *end || errno == ERANGE || v < lo || v > hi) {
    cli_error(MFPT_CMD ": %s %s: expected an integer from %ld to %ld", opt, val, lo, hi);
    return 2;
  }
  *x = v;
  return 0;
}

static int get_double(const char *text, double *x)
{
  char *end;
  errno = 0;
  *x = strtod(text, &end);
  return end == text || *end || errno == ERANGE || !isfinite(*x) ? -1 : 0;
}

/* S, a list S1,S2,... or FROM:TO:N (N values evenly spaced, ends included) */
static int parse_sigma(const char *text, mfpt_opts *g)
{
  char buf[4096];
  g->n_sigma = 0;
  if (!*text || strlen(text) >= sizeof buf) return bad("--sigma", text, "expected S, S1,S2,... or FROM:TO:N");
  strcpy(buf, text);
  char *c1 = strchr(buf, ':');
  if (c1) {
    char *c2 = strchr(c1 + 1, ':');
    double a, b;
    long n;
    if (!c2 || strchr(c2 + 1, ':')) return bad("--sigma", text, "expected FROM:TO:N");
    *c1 = *c2 = '\0';
    if (get_double(buf, &a) || get_double(c1 + 1, &b))
      return bad("--sigma", text, "FROM and TO must be finite numbers");
    if (get_long("--sigma", c2 + 1, 2, MFPT_MAX_SIGMA, &n)) return 2;
    for (long i = 0; i < n; i++) g->sigma[i] = a + (b - a) * (double)i / (double)(n - 1);
    g->n_sigma = (int)n;
  } else {
    char *save = NULL;
    for (char *t = strtok_r(buf, ",", &save); t; t = strtok_r(NULL, ",", &save)) {
      if (g->n_sigma >= MFPT_MAX_SIGMA) return bad("--sigma", text, "at most 1000 values");
      if (get_double(t, &g->sigma[g->n_sigma]))
        return bad("--sigma", text, "expected a list of finite numbers");
      g->n_sigma++;
    }
    if (g->n_sigma == 0) return bad("--sigma", text, "no value given");
  }
  for (int i = 0; i < g->n_sigma; i++)
    if (!(g->sigma[i] >= 0.0)) {
      cli_error(MFPT_CMD ": --sigma %s: the floor's standard deviation must be >= 0 (%g is negative)", text,
                g->sigma[i]);
      return 2;
    }
  return 0;
}

/* the command's own options out of argv (the rest stays for cli_parse) */
static int take_own(int *argc, char **argv, mfpt_opts *g)
{
  static const char *const names[] = {"sigma", "method", "walkers", "max-steps", "seed",  "threads",
                                      "mesh",  "cells",  "heights", "span",      "pilot", "integrator",
                                      "plot",  "exact-steps", "boundary", "interp", "outside"};
  enum { N_NAMES = sizeof names / sizeof names[0] };
  int k = 0, n = *argc;
  long x;
  for (int i = 0; i < n; i++) {
    const char *a = argv[i], *val = NULL;
    int which = -1;
    if (strncmp(a, "--", 2) == 0) {
      const char *eq = strchr(a + 2, '=');
      size_t len = eq ? (size_t)(eq - a - 2) : strlen(a + 2);
      for (int j = 0; j < N_NAMES; j++)
        if (strlen(names[j]) == len && strncmp(a + 2, names[j], len) == 0) which = j;
      if (which >= 0) {
        if (eq) val = eq + 1;
        else if (i + 1 < n) val = argv[++i];
        else {
          cli_error(MFPT_CMD ": option '--%s' needs a value", names[which]);
          return 2;
        }
      }
    }
    if (which < 0) {
      argv[k++] = argv[i];
      continue;
    }
    switch (which) {
    case 0:
      g->sigma_text = val;
      if (parse_sigma(val, g)) return 2;
      break;
    case 1:
      g->method_text = val;
      if (strcmp(val, "mc") == 0) g->method = M_MC;
      else if (strcmp(val, "markov") == 0) g->method = M_CHAIN;
      else if (strcmp(val, "both") == 0) g->method = M_MC | M_CHAIN;
      else return bad("--method", val, "expected mc, markov or both (the integrator is --integrator)");
      break;
    case 2:
      if (get_long("--walkers", val, 1, 100000000, &g->walkers)) return 2;
      break;
    case 3:
      if (get_long("--max-steps", val, 1, CLI_MAX_STEPS, &x)) return 2;
      g->max_steps = (int)x;
      break;
    case 4: {
      char *end;
      errno = 0;
      unsigned long long s = strtoull(val, &end, 10);
      if (end == val || *end || errno == ERANGE || val[0] == '-')
        return bad("--seed", val, "expected a non-negative integer");
      g->seed = (uint64_t)s;
      break;
    }
    case 5:
      if (get_long("--threads", val, 1, 1024, &x)) return 2;
      g->threads = (int)x;
      break;
    case 6:
      if (strcmp(val, "pca") == 0) g->pca = 1;
      else if (strcmp(val, "axis") == 0) g->pca = 0;
      else return bad("--mesh", val, "expected pca or axis");
      break;
    case 7:
      if (get_long("--cells", val, 2, MBD_MFPT_MAX_N, &x)) return 2;
      g->cells = (int)x;
      break;
    case 8:
      if (get_long("--heights", val, 1, 1000, &x)) return 2;
      g->heights = (int)x;
      break;
    case 9:
      if (get_double(val, &g->span) || !(g->span >= 0.0)) return bad("--span", val, "expected a number >= 0");
      break;
    case 10:
      if (get_long("--pilot", val, 2, 100000000, &g->pilot)) return 2;
      break;
    case 11:
      g->integrator = val;
      break;
    case 12:
      g->plot = val;
      break;
    case 13:
      if (get_long("--exact-steps", val, 1, 8, &x)) return 2;
      g->exact = (int)x;
      break;
    case 14:
      if (strcmp(val, "map") == 0) g->boundary = MBD_MFPT_BOUNDARY_MAP;
      else if (strcmp(val, "spread") == 0) g->boundary = MBD_MFPT_BOUNDARY_SPREAD;
      else return bad("--boundary", val, "expected map or spread");
      break;
    case 15:
      if (strcmp(val, "simplex") == 0) g->simplex = 1;
      else if (strcmp(val, "multilinear") == 0) g->simplex = 0;
      else return bad("--interp", val, "expected multilinear or simplex");
      break;
    case 16:
      if (strcmp(val, "clamp") == 0) g->clamp = 1;
      else if (strcmp(val, "leave") == 0) g->clamp = 0;
      else return bad("--outside", val, "expected clamp or leave");
      break;
    }
  }
  *argc = k;
  return 0;
}

static void fail(int json, const mbd_err *err)
{
  cli_error("%s", err->msg);
  if (json) cli_json_error(MFPT_CMD, err->code, err->msg);
}

/* rank 0's stop (its SIGINT, or a phase cut short) for every rank, at the
 * same point of every rank's run: the ranks go on or stop together */
static int agree_stop(int stop)
{
  int x = stop != 0;
  return mbdmpi_bcast_ints(&x, 1) ? 1 : x;
}

static void write_json(FILE *f, const mbd_model *m, const cli_record *rec, const char *oname, const double *v,
                       int nv, const mfpt_opts *g, const mfpt_point *pt)
{
  fprintf(f, "{");
  cli_record_json(f, rec, oname, 0);
  fprintf(f, ", \"model\": ");
  json_str(f, m->name);
  fprintf(f, ", ");
  json_independent(f, m);
  fprintf(f, ", \"fixed_point\": ");
  json_vec(f, v, nv);
  fprintf(f, ", \"results\": [");
  for (int k = 0; k < g->n_sigma; k++) {
    const mfpt_point *p = &pt[k];
    char sb[32];
    fprintf(f, "%s{\"sigma\": %s", k ? ", " : "", cli_record_g(p->sigma, sb));
    if (p->have_mc) {
      const mbd_mfpt_mc_result *r = &p->mc;
      fprintf(f, ", \"monte_carlo\": {\"mfpt\": ");
      json_num(f, r->mean);
      fprintf(f, ", \"stderr\": ");
      json_num(f, r->stderr_);
      fprintf(f, ", \"lower_bound\": ");
      json_num(f, r->lower);
      fprintf(f, ", \"walkers\": %ld, \"fallen\": %ld, \"censored\": %ld, \"maps\": %ld, \"shortest\": %d, "
                 "\"longest\": %d}",
              r->walkers, r->fallen, r->censored, r->maps, r->t_min, r->t_max);
    }
    if (p->have_ch) {
      const mbd_mfpt_chain_result *c = &p->ch;
      fprintf(f, ", \"markov\": {\"mfpt\": ");
      json_num(f, c->mfpt_vstar);
      fprintf(f, ", \"mfpt_stationary\": ");
      json_num(f, c->mfpt_inf);
      fprintf(f, ", \"lambda1\": ");
      json_num(f, c->lambda1);
      fprintf(f, ", \"fall_rate\": ");
      json_num(f, c->fall_rate);
      fprintf(f, ", \"leave_rate\": ");
      json_num(f, c->leave_rate);
      fprintf(f,
              ", \"states\": %ld, \"nonzeros\": %ld, \"maps\": %ld, \"boundary_maps\": %ld, \"iterations\": [%d, %d], "
              "\"converged\": %s",
              c->states, c->nnz, c->maps, c->boundary_maps, c->iter_power, c->iter_t, c->converged ? "true" : "false");
      fprintf(f, ", \"mesh\": {\"centre\": ");
      json_vec(f, p->mesh.c, nv);
      fprintf(f, ", \"vertices\": [");
      for (int i = 0; i < nv; i++) {
        fprintf(f, "%s", i ? ", " : "");
        json_vec(f, p->mesh.z[i], p->mesh.n[i]);
      }
      fprintf(f, "]");
      fprintf(f, ", \"axes\": [");
      for (int i = 0; i < nv; i++) {
        fprintf(f, "%s", i ? ", " : "");
        json_vec(f, p->mesh.U + i * nv, nv);
      }
      fprintf(f, "], \"pilot_walkers\": %ld}}", p->pilot.walkers);
    }
    fprintf(f, "}");
  }
  fprintf(f, "]}\n");
}

static void write_csv(FILE *f, const cli_record *rec, const char *oname, const mfpt_opts *g, const mfpt_point *pt)
{
  fprintf(f, "sigma,mc_mfpt,mc_stderr,mc_lower_bound,mc_walkers,mc_fallen,mc_censored,"
             "markov_mfpt,markov_mfpt_stationary,markov_lambda1,markov_leave_rate,markov_states\n");
  cli_record_write(f, rec, oname);   /* after the column names (record.h) */
  for (int k = 0; k < g->n_sigma; k++) {
    const mfpt_point *p = &pt[k];
    char sb[32];
    fprintf(f, "%s", cli_record_g(p->sigma, sb));
    if (p->have_mc)
      fprintf(f, ",%.17g,%.17g,%.17g,%ld,%ld,%ld", p->mc.mean, p->mc.stderr_, p->mc.lower, p->mc.walkers,
              p->mc.fallen, p->mc.censored);
    else fprintf(f, ",,,,,,");
    if (p->have_ch)
      fprintf(f, ",%.17g,%.17g,%.17g,%.17g,%ld\n", p->ch.mfpt_vstar, p->ch.mfpt_inf, p->ch.lambda1,
              p->ch.leave_rate, p->ch.states);
    else fprintf(f, ",,,,\n");
  }
}

static void write_text(FILE *f, const mbd_model *m, const double *v, int nv, const mfpt_opts *g,
                       const mbd_gait_opts *co, const mfpt_point *pt)
{
  char nb[160];
  fprintf(f, "Mean first-passage time of %s on stochastic terrain (floor heights N(0, sigma^2) a step)\n",
          m->name);
  fprintf(f, "fixed point:");
  for (int i = 0; i < nv; i++)
    fprintf(f, "  %s = %.10g", mbd_model_state_name(m, m->section.indep[i], nb, sizeof nb), v[i]);
  if (co->sim.method == MBD_INTEG_DOPRI5)
    fprintf(f, "\nmaps: %s, rtol = atol = %g\n", mbd_integ_name(co->sim.method), co->sim.rtol);
  else fprintf(f, "\nmaps: %s, dt = %g\n", mbd_integ_name(co->sim.method), co->sim.dt);
  for (int k = 0; k < g->n_sigma; k++) {
    const mfpt_point *p = &pt[k];
    fprintf(f, "sigma = %g m\n", p->sigma);
    if (p->have_mc) {
      const mbd_mfpt_mc_result *r = &p->mc;
      if (r->censored == 0)
        fprintf(f, "  Monte Carlo:  MFPT = %.4g +- %.2g steps (%ld walkers, seed %" PRIu64 "; %d to %d steps)\n",
                r->mean, r->stderr_, r->walkers, g->seed, r->t_min, r->t_max);
      else if (r->fallen > 0)
        fprintf(f,
                "  Monte Carlo:  MFPT = %.4g +- %.2g steps (geometric tail: %ld of %ld walkers still walking "
                "after %d steps; plain mean %.4g, a lower bound)\n",
                r->mean, r->stderr_, r->censored, r->walkers, g->max_steps, r->lower);
      else
        fprintf(f, "  Monte Carlo:  MFPT > %d steps (no walker of %ld fell)\n", g->max_steps, r->walkers);
    }
    if (p->have_ch) {
      const mbd_mfpt_chain_result *c = &p->ch;
      fprintf(f, "  Markov chain: MFPT = %.4g steps from v*, 1/(1 - lambda1) = %.4g (lambda1 = %.6f)\n",
              c->mfpt_vstar, c->mfpt_inf, c->lambda1);
      fprintf(f, "                %d^%d vertices (%s) x %d heights = %ld states, %ld maps", g->cells, nv,
              g->pca ? "pca" : "axis", g->heights, c->states, c->maps);
      if (g->boundary == MBD_MFPT_BOUNDARY_MAP) fprintf(f, " (%ld at the fall boundary)", c->boundary_maps);
      if (g->clamp) fprintf(f, "; per step %.3g fall%s\n", c->fall_rate, c->converged ? "" : " (NOT converged)");
      else
        fprintf(f, "; per step %.3g fall, %.3g leave the mesh%s\n", c->fall_rate, c->leave_rate,
                c->converged ? "" : " (NOT converged)");
    }
    if (p->have_mc && p->have_ch && p->mc.fallen > 0 && p->mc.stderr_ > 0)
      fprintf(f, "  difference:   %.2f standard errors\n", (p->ch.mfpt_vstar - p->mc.mean) / p->mc.stderr_);
  }
}

static int write_plot(const char *path, const mbd_model *m, const mfpt_opts *g, const mfpt_point *pt)
{
  plot_format pf;
  if (plot_format_from_path(path, &pf)) return -1;
  plot_doc *d = plot_doc_open(path, pf, 560, 380);
  if (!d) return -1;
  char title[200];
  snprintf(title, sizeof title, "%s: mean first-passage time on stochastic terrain", m->name);
  plot_doc_title(d, title);
  plot_axes a;
  plot_axes_init(&a, d, 0, 0, 560, 380, title, "sigma [m] (floor height per step)", "MFPT [steps] (log scale)");
  a.log_y = 1;
  int n = g->n_sigma;
  double *x = calloc((size_t)n * 4, sizeof *x);
  if (!x) {
    plot_doc_close(d, 0);
    cli_error("out of memory");
    return -1;
  }
  double *ymc = x + n, *ych = x + 2 * n, *yinf = x + 3 * n;
  for (int k = 0; k < n; k++) {
    x[k] = pt[k].sigma;
    ymc[k] = pt[k].have_mc && pt[k].mc.mean > 0 && isfinite(pt[k].mc.mean) ? log10(pt[k].mc.mean) : NAN;
    ych[k] = pt[k].have_ch && pt[k].ch.mfpt_vstar > 0 && isfinite(pt[k].ch.mfpt_vstar) ? log10(pt[k].ch.mfpt_vstar)
                                                                                        : NAN;
    yinf[k] = pt[k].have_ch && pt[k].ch.mfpt_inf > 0 && isfinite(pt[k].ch.mfpt_inf) ? log10(pt[k].ch.mfpt_inf) : NAN;
    if (pt[k].have_mc && pt[k].mc.fallen > 0) {
      double lo = pt[k].mc.mean - 2 * pt[k].mc.stderr_, hi = pt[k].mc.mean + 2 * pt[k].mc.stderr_;
      if (lo > 0) plot_axes_extend_xy(&a, x[k], log10(lo));
      if (hi > 0 && isfinite(hi)) plot_axes_extend_xy(&a, x[k], log10(hi));
    }
  }
  plot_axes_extend(&a, x, 1, ymc, 1, n);
  plot_axes_extend(&a, x, 1, ych, 1, n);
  plot_axes_begin(&a);
  plot_style smc = plot_style_color(0), sch = plot_style_color(1), sinf = plot_style_dashed(1);
  smc.marker = PLOT_MARK_CIRCLE;
  smc.marker_size = 3.5;
  sch.marker = PLOT_MARK_SQUARE;
  sch.marker_size = 3.5;
  int have_mc = 0, have_ch = 0;
  for (int k = 0; k < n; k++) {
    have_mc |= pt[k].have_mc;
    have_ch |= pt[k].have_ch;
  }
  if (have_mc) {
    plot_style ebar = plot_style_color(0);
    for (int k = 0; k < n; k++) {   /* ±2 standard errors */
      if (!pt[k].have_mc || !(pt[k].mc.fallen > 0)) continue;
      double lo = pt[k].mc.mean - 2 * pt[k].mc.stderr_, hi = pt[k].mc.mean + 2 * pt[k].mc.stderr_;
      double xx[2] = {x[k], x[k]}, yy[2] = {log10(fmax(lo, 1e-300)), log10(hi)};
      if (lo > 0 && isfinite(hi)) plot_line(&a, xx, 1, yy, 1, 2, ebar, NULL);
    }
    plot_line(&a, x, 1, ymc, 1, n, smc, "Monte Carlo (+-2 standard errors)");
  }
  if (have_ch) {
    plot_line(&a, x, 1, ych, 1, n, sch, "Markov chain, from v*");
    plot_line(&a, x, 1, yinf, 1, n, sinf, "Markov chain, 1/(1 - lambda1)");
  }
  plot_axes_end(&a);
  free(x);
  return plot_doc_close(d, 1) ? -1 : 0;
}

int cmd_mfpt(int argc, char **argv)
{
  mfpt_opts go;
  cli_opts o;
  int rc = 1, load_rc, json, csv, nv, start, rank = 0, size = 1, sync_pending = 0, agreed = 0;
  mbd_model *m = NULL;
  mbd_gait *g = NULL;
  mbd_err err;
  mbd_fp_result fp;
  double v[MBD_GAIT_MAX_NV];
  cli_record rec;
  cli_file cf = {0};
  mfpt_point *pt = NULL;
  char **rest = NULL;
  int nrest = 0;
  cli_rank_bar b = {{0}, 0, 0.0, 1};   /* over all the work (walkers and chain states) */
  memset(&go, 0, sizeof go);
  go.method = M_MC | M_CHAIN;
  go.method_text = "both";
  go.walkers = 1000;
  go.max_steps = 10000;
  go.seed = 1;
  go.pca = 0;   /* axis: measured closer to Monte Carlo than pca on the compass walker (doc/tutorial.md) */
  go.cells = 8;
  go.heights = 8;
  go.exact = EXACT_DEFAULT;
  go.boundary = MBD_MFPT_BOUNDARY_MAP;
  go.clamp = 1;
  go.span = 0.0;   /* the pilot's range, half even, half by its quantiles */
  go.pilot = 200;
  cli_record_init(&rec, MFPT_CMD);
  if (take_own(&argc, argv, &go)) return 2;
  if (!go.sigma_text) {
    cli_error(MFPT_CMD ": --sigma S (or S1,S2,... or FROM:TO:N) is required");
    return 2;
  }
  /* the integrator's --method for cli_parse */
  if (!(rest = calloc((size_t)argc + 3, sizeof *rest))) {
    cli_error("out of memory");
    return 1;
  }
  for (int i = 0; i < argc; i++) rest[nrest++] = argv[i];
  if (go.integrator) {
    rest[nrest++] = (char *)"--method";
    rest[nrest++] = (char *)go.integrator;
  }
  if (cli_parse(nrest, rest, MFPT_CMD, "set method dt format guess max-iter fp-tol out", &o) ||
      cli_format_ok(&o, MFPT_CMD, "text json csv")) {
    rc = 2;
    goto done;
  }
  for (int k = 0; k < go.n_sigma; k++)
    if ((go.method & M_CHAIN) && go.sigma[k] == 0.0) {
      cli_error(MFPT_CMD ": --sigma 0: the Markov chain needs sigma > 0 (on the level floor a stable gait "
                         "never falls); use --method mc");
      rc = 2;
      goto done;
    }
  plot_format pf;
  if (go.plot && plot_format_from_path(go.plot, &pf)) {
    cli_error(MFPT_CMD ": --plot %s: the file name must end in .svg, .png or .pdf", go.plot);
    rc = 2;
    goto done;
  }
  /* under mpirun every rank runs this; a failure before the agreement point
   * below makes every rank stop there (see done:) */
  if (mbdmpi_start() < 0) goto done;
  rank = mbdmpi_rank();
  size = mbdmpi_size();
  sync_pending = 1;
  if (rank > 0 && !freopen("/dev/null", "w", stdout)) goto done;   /* rank 0 prints */
  json = strcmp(o.format, "json") == 0;
  csv = strcmp(o.format, "csv") == 0;
  /* --codegen auto weighs the expected maps */
  double work = (double)go.n_sigma * ((go.method & M_MC ? (double)go.walkers * 10.0 : 0.0) +
                                      (go.method & M_CHAIN ? (double)go.pilot * 10.0 + 1000.0 : 0.0));
  o.steps = 1;
  o.points = work > 1e9 ? 1000000000 : (int)work;
  m = cli_load_as(&o, json ? MFPT_CMD : NULL, &load_rc);
  o.steps = -1;
  o.points = 0;
  if (!m) {
    rc = load_rc;
    goto done;
  }
  if (!(g = mbd_gait_alloc(m, &o.gait, &err))) {
    fail(json, &err);
    goto done;
  }
  nv = mbd_gait_nv(g);
  if ((go.method & M_CHAIN) && nv > MBD_MFPT_MAX_NV) {
    cli_error(MFPT_CMD ": the Markov chain meshes at most %d section variables (%s has %d); use --method mc",
              MBD_MFPT_MAX_NV, m->file, nv);
    rc = 2;
    goto done;
  }
  if (go.method & M_CHAIN) {
    double nvert = pow((double)go.cells, nv);
    if (pow((double)go.heights, go.exact) > 1e7) {
      cli_error(MFPT_CMD ": --exact-steps %d with %d heights: more than 1e7 maps", go.exact, go.heights);
      rc = 2;
      goto done;
    }
    if (go.boundary == MBD_MFPT_BOUNDARY_MAP && nvert * go.heights * go.heights * go.heights > 4e9) {
      cli_error(MFPT_CMD ": %d^%d vertices x %d heights is too large a chain for --boundary map (its flags: "
                "%.3g bytes; --boundary spread needs none)",
                go.cells, nv, go.heights, nvert * go.heights * go.heights * go.heights);
      rc = 2;
      goto done;
    }
    if (nvert * go.heights * go.heights > 2e9) {
      cli_error(MFPT_CMD ": %d^%d vertices x %d heights is too large a chain", go.cells, nv, go.heights);
      rc = 2;
      goto done;
    }
  }
  if (cli_record_opts(&rec, MFPT_CMD, m, &o, 1)) goto done;
  if (rank == 0 && o.out && cli_file_check(o.out)) goto done;   /* rank 0 writes */
  if (rank == 0 && go.plot && cli_file_check(go.plot)) goto done;
  if ((start = cli_start_point(&o, m, g, 1, "--guess", v, &err)) != 0) {
    if (start == 2) rc = 2;
    else fail(json, &err);
    goto done;
  }
  if (mbd_gait_fixedpoint(g, v, &fp, NULL, NULL, &err) != MBD_OK || !fp.fixed) {
    if (err.code == 0) mbd_err_set(&err, MBD_ENOCONV, "Newton did not reach a fixed point");
    mbd_err_prefix(&err, MFPT_CMD ": no gait to disturb: ");
    fail(json, &err);
    goto done;
  }
  /* the maps: Dormand–Prince at 1e-10 unless --integrator or --dt chose */
  mbd_gait_opts co = o.gait;
  if (!o.have_method && !o.have_dt) mbd_basin_integrator_default(&co.sim, 1e-8);
  {
    char bb[32];
    cli_record_vec(&rec, "fixed_point", v, nv);
    cli_record_sim(&rec, "maps", &co.sim);
    cli_record_add(&rec, "sigma", "%s", go.sigma_text);
    cli_record_add(&rec, "mfpt.method", "%s", go.method_text);
    if (go.method & M_MC) {
      cli_record_add(&rec, "mc.walkers", "%ld", go.walkers);
      cli_record_add(&rec, "mc.max_steps", "%d", go.max_steps);
    }
    cli_record_add(&rec, "seed", "%" PRIu64, go.seed);
    if (go.method & M_CHAIN) {
      cli_record_add(&rec, "markov.mesh", "%s", go.pca ? "pca" : "axis");
      cli_record_add(&rec, "markov.cells", "%d", go.cells);
      cli_record_add(&rec, "markov.heights", "%d", go.heights);
      cli_record_add(&rec, "markov.span", "%s", cli_record_g(go.span, bb));
      cli_record_add(&rec, "markov.pilot", "%ld", go.pilot);
      cli_record_add(&rec, "markov.exact_steps", "%d", go.exact);
      cli_record_add(&rec, "markov.boundary", "%s", go.boundary == MBD_MFPT_BOUNDARY_MAP ? "map" : "spread");
      cli_record_add(&rec, "markov.interp", "%s", go.simplex ? "simplex" : "multilinear");
      cli_record_add(&rec, "markov.outside", "%s", go.clamp ? "clamp" : "leave");
    }
    if (go.threads > 0) cli_record_add(&rec, "threads", "%d", go.threads);
    else cli_record_add(&rec, "threads", "auto");
    if (size > 1) cli_record_add(&rec, "mpi_ranks", "%d", size);
  }
  if (!(pt = calloc((size_t)go.n_sigma, sizeof *pt))) {
    cli_error("out of memory");
    goto done;
  }
  /* the agreement point: every rank set up; rank 0's v* everywhere */
  sync_pending = 0;
  if (!mbdmpi_all_ok(1)) goto done;
  agreed = 1;   /* from here every rank reaches done: at the same collective call */
  if (mbdmpi_bcast_doubles(v, nv)) {
    cli_error(MFPT_CMD ": MPI broadcast failed");
    goto done;
  }
  mbd_mfpt_dist dist = {rank, size, mbdmpi_mfpt_share, NULL};
  cli_catch_sigint(rank == 0);   /* SIGINT is rank 0's */
  b.on = rank == 0 && isatty(2);
  b.ranks = size;
  if (b.on) {
    double total = 0.0, nvert = pow((double)go.cells, nv);
    for (int k = 0; k < go.n_sigma; k++)
      total += (go.method & M_MC ? go.walkers : 0) + (go.method & M_CHAIN ? go.pilot + nvert * go.heights : 0);
    cli_progress_init(&b.p, "mfpt", total);
  }
  int halt = agree_stop(cli_interrupted);
  for (int k = 0; k < go.n_sigma && !halt; k++) {
    mfpt_point *p = &pt[k];
    mbd_mfpt_mc_spec ms = {go.sigma[k], go.walkers, go.max_steps, go.seed, go.threads, 0, size > 1 ? &dist : NULL};
    p->sigma = go.sigma[k];
    if (go.method & M_MC) {
      if (mbd_mfpt_mc(m, &co, mbd_gait_data(g)->p, v, &ms, &p->mc, NULL, cli_rank_bar_show, &b, &cli_interrupted,
                      &err) != MBD_OK) {
        fail(json, &err);
        goto done;
      }
      b.base += (double)go.walkers;
      p->have_mc = p->mc.complete;
      halt = agree_stop(cli_interrupted || !p->mc.complete);
    }
    if ((go.method & M_CHAIN) && !halt) {
      mbd_mfpt_mc_spec ps = ms;
      mbd_mfpt_chain_spec cs = {go.sigma[k], go.heights, go.threads, go.exact, 0, 0.0, ms.dist,
                                go.boundary};
      ps.walkers = go.pilot;
      ps.keep = 1;
      if (ps.max_steps > MFPT_PILOT_STEPS) ps.max_steps = MFPT_PILOT_STEPS;
      if (mbd_mfpt_mc(m, &co, mbd_gait_data(g)->p, v, &ps, &p->pilot, NULL, cli_rank_bar_show, &b,
                      &cli_interrupted, &err) != MBD_OK ||
          (p->pilot.complete &&
           mbd_mfpt_mesh_from_mc(&p->pilot, nv, go.pca, go.span, go.cells, &p->mesh, &err) != MBD_OK)) {
        fail(json, &err);
        goto done;
      }
      b.base += (double)go.pilot;
      p->mesh.simplex = go.simplex;
      p->mesh.clamp = go.clamp;
      if (p->pilot.complete &&
          mbd_mfpt_chain(m, &co, mbd_gait_data(g)->p, v, &p->mesh, &cs, &p->ch, cli_rank_bar_show, &b,
                         &cli_interrupted, &err) != MBD_OK) {
        fail(json, &err);
        goto done;
      }
      b.base += pow((double)go.cells, nv) * go.heights;
      p->have_ch = p->pilot.complete && p->ch.complete;
      halt = agree_stop(cli_interrupted || !p->have_ch);
      mbd_mfpt_mc_result_free(&p->pilot);
    }
  }
  if (b.on) cli_progress_done(&b.p);
  if (halt) {
    if (rank == 0) {
      cli_error(MFPT_CMD ": interrupted: nothing written");
      rc = 130;
    } else rc = 0;   /* rank 0 tells */
    goto done;
  }
  if (rank != 0) {   /* rank 0 writes */
    rc = 0;
    goto done;
  }
  FILE *f = stdout;
  char oname[256] = "-";
  if (o.out) {
    if (cli_file_open(&cf, o.out)) goto done;
    f = cf.f;
    cli_record_output(o.out, oname, sizeof oname);
  }
  if (json) write_json(f, m, &rec, oname, v, nv, &go, pt);
  else if (csv) write_csv(f, &rec, oname, &go, pt);
  else write_text(f, m, v, nv, &go, &co, pt);
  if (o.out && cli_file_commit(&cf)) goto done;
  if (go.plot && write_plot(go.plot, m, &go, pt)) goto done;
  if (!json && !csv && (o.out || go.plot))
    printf("written to %s%s%s\n", o.out ? o.out : "", o.out && go.plot ? " and " : "", go.plot ? go.plot : "");
  rc = 0;
done:
  if (sync_pending) (void)mbdmpi_all_ok(0);   /* failed before the agreement: release the others */
  if (agreed && size > 1) mbdmpi_cancel_drain();
  mbdmpi_stop();
  if (cf.f) cli_file_abort(&cf);
  if (pt)
    for (int k = 0; k < go.n_sigma; k++) mbd_mfpt_mc_result_free(&pt[k].pilot);
  free(pt);
  free(rest);
  cli_record_free(&rec);
  mbd_gait_free(g);
  mbd_model_free(m);
  return rc;
}
