/* mbd-run/cmd_analyse.c — the main job: the paper's analysis of a model
 * (default: the bundled default model, the paper's walker).  Model summary, fixed point from the
 * paper's guess with its iteration history, eigenvalues and verdict, gait
 * figures, then simulated steps written to a CSV.  --format json: the same
 * as one JSON object on stdout (an error: a JSON error object, and the
 * message on stderr). */
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "mbd-run/cli.h"
#include "mbd-run/record.h"


typedef struct iter_log {
  int nv, json, n;
  mbd_fp_iter it[64];
} iter_log;

static int print_iter(void *ctx, const mbd_fp_iter *it)
{
  iter_log *lg = ctx;
  if (lg->json) {
    if (lg->n < 64) lg->it[lg->n++] = *it;
    return 0;
  }
  printf("  %3d  ", it->iter);
  for (int i = 0; i < lg->nv; i++) printf(" %12.8f", it->v[i]);
  printf("   |dv| %.3e%s\n", it->step, it->damping < 1.0 ? " (damped)" : "");
  return 0;
}

typedef struct sample_ctx {
  FILE *f;
  mbd_data *s;
} sample_ctx;

static int observe(void *ctx, const mbd_model *mm, const mbd_data *dd, const mbd_event *ev)
{
  sample_ctx *c = ctx;
  (void)ev;
  mbd_data_copy_state(mm, c->s, dd);
  double e = mbd_energy(mm, c->s);
  fprintf(c->f, "%.12g", dd->t);
  for (int i = 0; i < 2 * mm->nq; i++) fprintf(c->f, ",%.12g", dd->q[i]);
  fprintf(c->f, ",%.12g\n", e);
  return 0;
}

/* an error: the message on stderr, with --format json also as JSON */
static void fail(int json, const mbd_err *err)
{
  cli_error("%s", err->msg);
  if (json) cli_json_error("analyse", err->code, err->msg);
}

int cmd_analyse(int argc, char **argv)
{
  cli_opts o;
  int load_rc;
  mbd_model *m;
  mbd_gait *g = NULL;
  mbd_err err;
  mbd_fp_result res;
  double v[MBD_GAIT_MAX_NV];
  int rc = 1, nv, json, start;
  char nb[160];
  iter_log lg;
  cli_record rec;
  cli_record_init(&rec, "analyse");
  if (cli_parse(argc, argv, "analyse", "set method dt tol guess steps out jacobian map-steps format",
                &o) ||
      cli_format_ok(&o, "analyse", "text json"))
    return 2;
  const char *out = o.out ? o.out : "walk.csv";
  if (cli_file_check(out)) return 1;   /* before the work */
  json = strcmp(o.format, "json") == 0;
  memset(&lg, 0, sizeof lg);
  lg.json = json;
  if (!(m = cli_load_as(&o, json ? "analyse" : NULL, &load_rc))) return load_rc;
  if (o.steps < 0) o.steps = 10;
  if (cli_record_opts(&rec, "analyse", m, &o, 1)) goto done;
  if (!json) {
    printf("== model %s (%s)\n", m->name, m->file);
    printf("   %d coordinates, %d parameters, %d unilateral constraints; equations generated in %.1f ms\n",
           m->nq, m->np, m->nc, 1e3 * m->gen_seconds);
    printf("   parameters:");
    for (int i = 0; i < m->np; i++) printf(" %s=%g", m->p_names[i], m->p_default[i]);
    printf("\n");
  }
  if (!(g = mbd_gait_alloc(m, &o.gait, &err))) {
    fail(json, &err);
    goto done;
  }
  nv = lg.nv = mbd_gait_nv(g);
  if ((start = cli_start_point(&o, m, g, 1, "--guess", v, &err)) != 0) {
    if (start == 2) rc = 2;
    else fail(json, &err);
    goto done;
  }
  if (!json) {
    printf("\n== fixed point by Newton-Raphson (eq 10), %s dt = %g\n      ",
           mbd_integ_name(o.gait.sim.method), o.gait.sim.dt);
    for (int i = 0; i < nv; i++) printf(" %12s", mbd_model_state_name(m, m->section.indep[i], nb, sizeof nb));
    printf("\n");
  }
  if (mbd_gait_fixedpoint(g, v, &res, print_iter, &lg, &err) != MBD_OK) {
    fail(json, &err);
    goto done;
  }
  if (!json) {
    printf("converged in %d iterations\n\n", res.iterations);
    cli_report_fixedpoint(m, v, &res, nv);
  }

  /* simulate steps from the fixed point and write the trajectory */
  int steps = o.steps >= 0 ? o.steps : 10;
  mbd_data *d = mbd_gait_data(g);
  if (mbd_section_state(m, d, nv, m->section.indep, v, &err) != MBD_OK) {
    fail(json, &err);
    goto done;
  }
  /* the whole state at the fixed point: the independent values and the
   * dependent ones from the constraints (the paper's Table 2) */
  double state[2 * 64];
  int nstate = 2 * m->nq < 128 ? 2 * m->nq : 128;
  memcpy(state, d->q, (size_t)nstate * sizeof(double));
  if (!json) {
    printf("\nstate at the fixed point (dependent values from the constraints):\n");
    for (int i = 0; i < 2 * m->nq; i++) {
      int indep = 0;
      for (int k = 0; k < nv; k++) indep |= m->section.indep[k] == i;
      printf("  %-10s = %12.4f   %s\n", mbd_model_state_name(m, i, nb, sizeof nb), d->q[i],
             indep ? "independent" : "dependent");
    }
  }
  mbd_sim_opts so = o.gait.sim;
  so.energy = 1;
  mbd_sim *sim = mbd_sim_alloc(m, &so, &err);
  if (!sim) {
    fail(json, &err);
    goto done;
  }
  cli_file cf;
  if (cli_file_open(&cf, out)) {
    if (json) cli_json_error("analyse", MBD_EIO, "cannot create the trajectory file (see stderr)");
    mbd_sim_free(sim);
    goto done;
  }
  char oname[256];
  cli_record_output(out, oname, sizeof oname);
  fprintf(cf.f, "t");
  for (int i = 0; i < 2 * m->nq; i++) {
    fputc(',', cf.f);
    cli_csv_field(cf.f, mbd_model_state_name(m, i, nb, sizeof nb));   /* quoted if a name needs it */
  }
  fprintf(cf.f, ",energy\n");
  cli_record_write(cf.f, &rec, oname);   /* after the column names (record.h) */
  mbd_sim_result sr;
  /* a light observer: state and energy per sample */
  sample_ctx cx = {cf.f, mbd_data_alloc(m, &err)};
  if (!cx.s) {
    fail(json, &err);
    cli_file_abort(&cf);
    mbd_sim_free(sim);
    goto done;
  }
  mbd_sim_set_observer(sim, observe, &cx);
  int src = mbd_sim_run(sim, d, steps, INFINITY, &sr, &err);
  mbd_data_free(cx.s);
  mbd_sim_free(sim);
  if (src != MBD_OK) {
    cli_file_abort(&cf);
    fail(json, &err);
    goto done;
  }
  if (cli_file_commit(&cf)) {
    if (json) cli_json_error("analyse", MBD_EIO, "cannot write the trajectory file (see stderr)");
    goto done;
  }
  if (json) {
    printf("{");
    cli_record_json(stdout, &rec, "-", 0);
    printf(", \"model\": ");
    json_str(stdout, m->name);
    printf(", \"file\": ");
    json_str(stdout, m->file);
    printf(", \"coordinates\": %d, \"constraints\": %d, \"parameters\": {", m->nq, m->nc);
    for (int i = 0; i < m->np; i++) {
      printf("%s", i ? ", " : "");
      json_str(stdout, m->p_names[i]);
      printf(": ");
      json_num(stdout, mbd_gait_data(g)->p[i]);
    }
    printf("}, \"method\": ");
    json_str(stdout, mbd_integ_name(o.gait.sim.method));
    printf(", \"dt\": ");
    json_num(stdout, o.gait.sim.dt);
    printf(", ");
    cli_json_fixedpoint(m, v, &res, nv, lg.it, lg.n, 1);
    printf(", \"state\": {");
    for (int i = 0; i < nstate; i++) {
      printf("%s", i ? ", " : "");
      json_str(stdout, mbd_model_state_name(m, i, nb, sizeof nb));
      printf(": ");
      json_num(stdout, state[i]);
    }
    printf("}, \"simulation\": {\"steps\": %d, \"outcome\": ", sr.steps);
    json_str(stdout, mbd_outcome_name(sr.outcome));
    printf(", \"energy_drift_max\": ");
    json_num(stdout, sr.drift_max);
    printf(", \"out\": ");
    json_str(stdout, out);
    printf("}}\n");
  } else {
    printf("\n== %d steps simulated from the fixed point: outcome %s, max energy drift %.2e J\n",
           sr.steps, mbd_outcome_name(sr.outcome), sr.drift_max);
    printf("   trajectory written to %s\n", out);
  }
  rc = sr.outcome == MBD_OUT_COMPLETED ? 0 : 3;
done:
  cli_record_free(&rec);
  mbd_gait_free(g);
  mbd_model_free(m);
  return rc;
}

