/* mbd-run/cmd_fixedpoint.c — `mbd-run fixedpoint` (Newton–Raphson, eq 10)
 * and `mbd-run stability` (Jacobian and eigenvalues at a point): wse_lca. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "mbd-run/cli.h"
#include "mbd-run/plot.h"
#include "mbd-run/record.h"

static int print_iter(void *ctx, const mbd_fp_iter *it)
{
  const int *n = ctx;
  printf("  %3d  ", it->iter);
  for (int i = 0; i < *n; i++) printf(" %12.8f", it->v[i]);
  printf("   |S(v)-v| %.3e  |dv| %.3e%s\n", it->residual, it->step,
         it->damping < 1.0 ? "  (damped)" : "");
  return 0;
}

typedef struct hist {
  mbd_fp_iter it[64];
  int n;
} hist;

static int record_iter(void *ctx, const mbd_fp_iter *it)
{
  hist *h = ctx;
  if (h->n < 64) h->it[h->n++] = *it;
  return 0;
}

void cli_report_fixedpoint(const mbd_model *m, const double *v, const mbd_fp_result *r, int nv)
{
  char nb[160];
  printf("%s\n", r->fixed ? "fixed point:" : "the point (not a fixed point):");
  for (int i = 0; i < nv; i++)
    printf("  %-10s = %15.10f\n", mbd_model_state_name(m, m->section.indep[i], nb, sizeof nb), v[i]);
  printf("eigenvalues of the step-to-step Jacobian%s\n",
         r->fixed ? ":" : " at this point (no stability verdict: not a fixed point):");
  for (int i = 0; i < nv; i++) {
    if (r->im[i] == 0.0) printf("  %10.6f            |%.6f|\n", r->re[i], fabs(r->re[i]));
    else printf("  %10.6f %+10.6fi  |%.6f|\n", r->re[i], r->im[i], hypot(r->re[i], r->im[i]));
  }
  if (r->family > 0)
    printf("family: %d eigenvalue%s 1 (I - J has rank %d of %d: the fixed points form a %d-parameter "
           "family); the others: max |lambda| = %.6f\n",
           r->family, r->family > 1 ? "s are" : " is", nv - r->family, nv, r->family, r->max_abs_transverse);
  if (r->fixed && r->family > 0)
    printf("verdict: %s (max |lambda| of the others = %.6f)\n",
           r->stable ? "stable, neutral along the family" : "unstable", r->max_abs_transverse);
  else if (r->fixed)
    printf("verdict: %s (max |lambda| = %.6f)\n", r->stable ? "stable" : "unstable", r->max_abs);
  else
    printf("max |lambda| = %.6f (not a verdict)\n", r->max_abs);
  printf("step period %.6f s, step length %.6f m, speed %.6f m/s%s\n", r->info.period,
         r->info.length, r->info.period > 0 ? r->info.length / r->info.period : 0.0,
         r->fixed ? "" : " (the step from this point)");
}

void cli_json_fixedpoint(const mbd_model *m, const double *v, const mbd_fp_result *r, int nv,
                         const mbd_fp_iter *its, int n_its, int with_iter)
{
  char nb[160];
  json_independent(stdout, m);
  printf(", \"%s\": [", with_iter ? "fixed_point" : "at");
  for (int i = 0; i < nv; i++) {
    printf("%s", i ? ", " : "");
    json_num(stdout, v[i]);
  }
  printf("], \"is_fixed_point\": %s", r->fixed ? "true" : "false");
  printf(", \"section_difference\": ");
  json_num(stdout, r->info.section_diff);
  printf(", \"section_variable\": ");
  if (r->info.section_var >= 0) json_str(stdout, mbd_model_state_name(m, r->info.section_var, nb, sizeof nb));
  else printf("null");
  if (with_iter) {
    printf(", \"converged\": %s, \"iterations\": %d", r->converged ? "true" : "false", r->iterations);
    printf(", \"history\": [");
    for (int k = 0; its && k < n_its; k++) {
      printf("%s{\"iter\": %d, \"residual\": ", k ? ", " : "", its[k].iter);
      json_num(stdout, its[k].residual);
      printf(", \"step\": ");
      json_num(stdout, its[k].step);
      printf(", \"damping\": ");
      json_num(stdout, its[k].damping);
      printf("}");
    }
    printf("]");
  }
  printf(", \"residual\": ");
  json_num(stdout, r->residual);
  printf(", \"eigenvalues\": [");
  for (int i = 0; i < nv; i++) {
    printf("%s[", i ? ", " : "");
    json_num(stdout, r->re[i]);
    printf(", ");
    json_num(stdout, r->im[i]);
    printf("]");
  }
  printf("], \"jacobian\": [");
  for (int i = 0; i < nv; i++) {
    printf("%s[", i ? ", " : "");
    for (int j = 0; j < nv; j++) {
      printf("%s", j ? ", " : "");
      json_num(stdout, r->J[i + j * nv]);
    }
    printf("]");
  }
  printf("], \"max_abs_eigenvalue\": ");
  json_num(stdout, r->max_abs);
  printf(", \"family\": %d, \"max_abs_transverse\": ", r->family);
  json_num(stdout, r->max_abs_transverse);
  printf(", \"stable\": %s, \"step_period\": ", !r->fixed ? "null" : r->stable ? "true" : "false");
  json_num(stdout, r->info.period);
  printf(", \"step_length\": ");
  json_num(stdout, r->info.length);
  printf(", \"speed\": ");
  json_num(stdout, r->info.period > 0 ? r->info.length / r->info.period : 0.0);
}

/* The gait's friction need over the map's steps from v (one run with the
 * friction tracked, at the gait's parameters): need[c] for every foot
 * (has_stance = has_impact = 0 for the others).  MBD_OK or an error. */
static int gait_friction(mbd_gait *g, const cli_opts *o, const double *v, mbd_friction_need *need,
                         mbd_err *err)
{
  const mbd_model *m = mbd_gait_model(g);
  mbd_sim_opts so = o->gait.sim;
  mbd_sim_result r;
  mbd_data *d = mbd_data_alloc(m, err);
  mbd_sim *s = NULL;
  int rc = d ? MBD_OK : MBD_ENOMEM;
  so.friction = 1;
  if (rc == MBD_OK && !(s = mbd_sim_alloc(m, &so, err))) rc = MBD_ENOMEM;
  if (rc == MBD_OK) {
    memcpy(d->p, mbd_gait_data(g)->p, (size_t)m->np * sizeof(double));
    rc = mbd_section_state(m, d, mbd_gait_nv(g), m->section.indep, v, err);
  }
  if (rc == MBD_OK) rc = mbd_sim_run(s, d, o->gait.map_steps, INFINITY, &r, err);
  for (int c = 0; c < m->nc; c++)
    if (rc != MBD_OK || mbd_sim_friction(s, c, 1, &need[c]) != MBD_OK) memset(&need[c], 0, sizeof need[c]);
  mbd_sim_free(s);
  mbd_data_free(d);
  return rc;
}

static void report_json(const cli_record *rec, const mbd_model *m, const double *v, const mbd_fp_result *r,
                        int nv, const hist *h, int with_iter, const mbd_friction_need *need)
{
  printf("{");
  cli_record_json(stdout, rec, "-", 0);
  printf(", \"model\": ");
  json_str(stdout, m->name);
  printf(", ");
  cli_json_fixedpoint(m, v, r, nv, h ? h->it : NULL, h ? h->n : 0, with_iter);
  printf(", \"friction_need\": [");
  for (int c = 0, k = 0; c < m->nc; c++) {
    if (!need[c].has_stance && !need[c].has_impact) continue;
    if (k++) printf(", ");
    cli_json_friction(stdout, m, c, &need[c]);
  }
  printf("]}\n");
}

/* an error: the message on stderr, and with --format json the JSON error
 * object on stdout */
static void fail(const char *cmd, int json, const mbd_err *err)
{
  cli_error("%s", err->msg);
  if (json) cli_json_error(cmd, err->code, err->msg);
}

static int run(int argc, char **argv, int fixed)
{
  cli_opts o;
  int load_rc;
  mbd_model *m;
  mbd_gait *g = NULL;
  mbd_err err;
  mbd_fp_result res;
  hist h = {0};
  mbd_friction_need *need = NULL;
  double v[MBD_GAIT_MAX_NV];
  int rc = 1, nv, json, start;
  const char *cmd = fixed ? "fixedpoint" : "stability";
  cli_record rec;
  cli_record_init(&rec, cmd);
  /* --plot FILE (the eigenvalue plot) is taken out before the common parser */
  const char *plot_path = NULL;
  {
    int k = 0;
    for (int i = 0; i < argc; i++) {
      if (strcmp(argv[i], "--plot") == 0) {
        if (i + 1 >= argc) {
          cli_error("%s: option '--plot' needs a file name", cmd);
          return 2;
        }
        plot_path = argv[++i];
      } else if (strncmp(argv[i], "--plot=", 7) == 0) {
        plot_path = argv[i] + 7;
      } else {
        argv[k++] = argv[i];
      }
    }
    argc = k;
    plot_format pf;
    if (plot_path && plot_format_from_path(plot_path, &pf)) {
      cli_error("%s: --plot %s: the file name must end in .svg, .png or .pdf", cmd, plot_path);
      return 2;
    }
    if (plot_path && (plot_ready() || cli_file_check(plot_path))) return 1;   /* before the work */
  }
  if (cli_parse(argc, argv, cmd,
                fixed ? "set method dt tol format guess jacobian map-steps max-iter fp-tol"
                      : "set method dt tol format at jacobian map-steps fp-tol",
                &o) ||
      cli_format_ok(&o, cmd, "text json"))
    return 2;
  if (!fixed && !o.have_vec) {
    cli_error("stability: --at a,b,c is required");
    return 2;
  }
  json = strcmp(o.format, "json") == 0;
  if (!(m = cli_load_as(&o, json ? cmd : NULL, &load_rc))) return load_rc;
  if (cli_record_opts(&rec, cmd, m, &o, 1)) goto done;
  if (!(g = mbd_gait_alloc(m, &o.gait, &err))) {
    fail(cmd, json, &err);
    goto done;
  }
  nv = mbd_gait_nv(g);
  if ((start = cli_start_point(&o, m, g, 0, fixed ? "--guess" : "--at", v, &err)) != 0) {
    if (start == 2) rc = 2;
    else fail(cmd, json, &err);
    goto done;
  }
  if (fixed) {
    if (!json) {
      char nb[160];
      printf("Newton-Raphson on the step map of %s (%s, %s Jacobian)\n      ", m->name,
             mbd_integ_name(o.gait.sim.method), mbd_jac_name(o.gait.jac));
      for (int i = 0; i < nv; i++)
        printf(" %12s", mbd_model_state_name(m, m->section.indep[i], nb, sizeof nb));
      printf("\n");
    }
    int src = json ? mbd_gait_fixedpoint(g, v, &res, record_iter, &h, &err)
                   : mbd_gait_fixedpoint(g, v, &res, print_iter, &nv, &err);
    if (src != MBD_OK) {
      fail(cmd, json, &err);
      goto done;
    }
    /* res holds |S(v*) − v*|, the step from v* and the fixed flag of the
     * map Newton made at v* itself (a map is a function of v alone): no
     * second map (it cost 3 % of the process) */
  } else {
    if (mbd_gait_stability(g, v, &res, &err) != MBD_OK) {
      fail(cmd, json, &err);
      goto done;
    }
  }
  /* the friction need of the step from v (the gait's at a fixed point) */
  if (!(need = calloc((size_t)m->nc + 1, sizeof *need))) {
    cli_error("%s: out of memory", cmd);
    goto done;
  }
  if (gait_friction(g, &o, v, need, &err) != MBD_OK) {
    fail(cmd, json, &err);
    goto done;
  }
  if (json) report_json(&rec, m, v, &res, nv, &h, fixed, need);
  else {
    if (fixed) printf("converged in %d iterations, |S(v*) - v*| = %.3e\n", res.iterations, res.residual);
    else if (res.fixed) printf("|S(v) - v| = %.3e at the given point\n", res.residual);
    else {
      printf("|S(v) - v| = %.3e at the given point: not a fixed point (--fp-tol %g)\n",
             res.residual, o.gait.fp_tol);
      if (!(res.info.section_diff <= o.gait.fp_tol)) {
        char nb[160];
        printf("the state after the step is not the section's completion of S(v): %s = %.10g "
               "after the step, %.10g completed (the section does not hold it)\n",
               mbd_model_state_name(m, res.info.section_var, nb, sizeof nb), res.info.section_after,
               res.info.section_completed);
      }
    }
    cli_report_fixedpoint(m, v, &res, nv);
    for (int c = 0; c < m->nc; c++) {
      char b1[32], b2[32];
      const mbd_friction_need *n = &need[c];
      if (!n->has_stance && !n->has_impact) continue;
      printf("friction need of %s over the step: stance max %s", m->contacts[c].name,
             n->has_stance ? cli_need_text(n->stance, b1, sizeof b1) : "-");
      if (n->has_stance) printf(" at t = %.6f s", n->t_stance);
      printf(", impact %s", n->has_impact ? cli_need_text(n->impact, b2, sizeof b2) : "-");
      if (isfinite(n->mu)) printf(" (mu = %g)", n->mu);
      printf("\n");
    }
  }
  if (plot_path) {
    if (plot_eigenvalues(plot_path, m, nv, res.re, res.im, res.max_abs, res.fixed ? res.stable : -1))
      goto done;
    if (!json) printf("eigenvalue plot written to %s\n", plot_path);
  }
  rc = 0;
done:
  free(need);
  cli_record_free(&rec);
  mbd_gait_free(g);
  mbd_model_free(m);
  return rc;
}

int cmd_fixedpoint(int argc, char **argv) { return run(argc, argv, 1); }
int cmd_stability(int argc, char **argv) { return run(argc, argv, 0); }
