/* mbd-run/cmd_simulate.c — `mbd-run simulate`: the hybrid simulation
 * (wse_scw), a trajectory CSV and the event log (wse_ech's energy check). */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "mbd-run/cli.h"
#include "mbd-run/progress.h"
#include "mbd-run/record.h"

typedef struct rec {
  const mbd_model *m;
  const mbd_sim *sim;     /* its friction need (mbd_sim_friction) */
  mbd_friction_need *need;   /* nc per logged impact: the window it ends */
  mbd_data *scratch;      /* for gaps at samples */
  FILE *csv;
  int json;
  int text;
  mbd_event *ev;          /* every impact (steps and others, e.g. a knee) */
  int n_ev, cap;
  int n_steps;
  mbd_event *sl;          /* Coulomb sliding: every slide and stick (phase 1), in time order */
  int n_sl, cap_sl;
  double drift_since;     /* energy drift of the modes ended by lift-offs since the last impact */
  int oom;                /* the event log could not grow: the run was stopped */
  cli_progress progress;  /* on stderr when it is a terminal */
} rec;

/* ",PREFIX NAME SUFFIX" as one CSV field (quoted if a name needs it) */
static void field3(FILE *f, const char *pre, const char *name, const char *suf)
{
  char buf[1024];
  snprintf(buf, sizeof buf, "%s%s%s", pre, name, suf);
  fputc(',', f);
  cli_csv_field(f, buf);
}

static void csv_header(const mbd_model *m, FILE *f)
{
  fprintf(f, "t");
  for (int i = 0; i < m->nq; i++) field3(f, "", m->q_names[i], "");
  for (int i = 0; i < m->nq; i++) field3(f, "", m->q_names[i], "'");
  /* one column per force component, as the rows write them: the normal
   * force, a circle's tangential force (_t), a spatial foot's two
   * tangential forces along x and z (_tx, _tz) */
  for (int c = 0; c < m->nc; c++) {
    int nk = m->contacts[c].ncomp;
    field3(f, "F_", m->contacts[c].name, "_n");
    if (nk == 2) field3(f, "F_", m->contacts[c].name, "_t");
    if (nk == 3) {
      field3(f, "F_", m->contacts[c].name, "_tx");
      field3(f, "F_", m->contacts[c].name, "_tz");
    }
  }
  for (int c = 0; c < m->nc; c++) field3(f, "gap_", m->contacts[c].name, "");
  for (int c = 0; c < m->nc; c++)
    if (m->contacts[c].ncomp > 1) field3(f, "need_", m->contacts[c].name, "");
  fprintf(f, ",kinetic,potential,energy,active\n");
}

static int observe(void *ctx, const mbd_model *m, const mbd_data *d, const mbd_event *ev)
{
  rec *r = ctx;
  (void)m;
  if (ev && ev->kind == MBD_EV_LIFTOFF && ev->phase == 1 && ev->drift > r->drift_since)
    r->drift_since = ev->drift;
  if (ev && (ev->kind == MBD_EV_SLIDE || ev->kind == MBD_EV_STICK) && ev->phase == 1) {
    if (r->n_sl == r->cap_sl) {
      int cap = r->cap_sl ? 2 * r->cap_sl : 16;
      mbd_event *n = realloc(r->sl, (size_t)cap * sizeof *n);
      if (!n) {
        r->oom = 1;
        return 1;
      }
      r->sl = n;
      r->cap_sl = cap;
    }
    r->sl[r->n_sl++] = *ev;
  }
  if (ev && ev->kind == MBD_EV_IMPACT && ev->phase == 1) {
    /* every impact is logged, the steps and the others (a knee striking
     * its stop); its energy drift covers every mode since the last impact,
     * also those that lift-offs ended */
    if (r->n_ev == r->cap) {
      int cap = r->cap ? 2 * r->cap : 64;
      mbd_event *n = realloc(r->ev, (size_t)cap * sizeof *n);
      if (n) r->ev = n;
      mbd_friction_need *fn = n ? realloc(r->need, (size_t)cap * (size_t)(m->nc + 1) * sizeof *fn) : NULL;
      if (!n || !fn) {
        r->oom = 1;
        return 1;
      }
      r->need = fn;
      r->cap = cap;
    }
    /* the friction need of the window this impact ends */
    for (int c = 0; c < m->nc; c++) {
      mbd_friction_need *fn = &r->need[(size_t)r->n_ev * (size_t)m->nc + (size_t)c];
      if (mbd_sim_friction(r->sim, c, 0, fn) != MBD_OK) memset(fn, 0, sizeof *fn);
    }
    mbd_event *e = &r->ev[r->n_ev++];
    *e = *ev;
    if (r->drift_since > e->drift) e->drift = r->drift_since;
    r->drift_since = 0.0;
    if (ev->is_step) cli_progress_update(&r->progress, ++r->n_steps);
  }
  if (!r->csv) return 0;
  /* one row per sample; at an impact a row before and one after */
  mbd_data *s = r->scratch;
  mbd_data_copy_state(m, s, d);
  mbd_positions(m, s);
  mbd_aux(m, s);
  FILE *f = r->csv;
  fprintf(f, "%.12g", d->t);
  for (int i = 0; i < 2 * m->nq; i++) fprintf(f, ",%.12g", d->q[i]);
  for (int c = 0; c < m->nc; c++)
    for (int k = 0; k < m->contacts[c].ncomp; k++)
      fprintf(f, ",%.10g", d->active[c] ? d->lambda[m->contacts[c].comp0 + k] : 0.0);
  for (int c = 0; c < m->nc; c++) fprintf(f, ",%.10g", s->pos[m->contacts[c].comp0]);
  /* the friction need |F_t|/F_n of each foot (0 when not enforced, like its
   * forces; inf: unbounded, F_n <= 0 with F_t != 0) */
  for (int c = 0; c < m->nc; c++) {
    if (m->contacts[c].ncomp < 2) continue;
    double need = 0.0;
    if (d->active[c]) {
      const int k = m->contacts[c].comp0;
      double fn = d->lambda[k], ft = 0.0;
      for (int j = 1; j < m->contacts[c].ncomp; j++) ft = hypot(ft, d->lambda[k + j]);
      need = fn > 0.0 ? ft / fn : ft > 0.0 ? INFINITY : 0.0;
    }
    if (need == INFINITY) fputs(",inf", f);
    else fprintf(f, ",%.10g", need);
  }
  double ke = s->aux[m->aux.kinetic], pe = s->aux[m->aux.potential];
  fprintf(f, ",%.12g,%.12g,%.12g,", ke, pe, ke + pe);
  /* the active contacts joined by '+', one field: quoted only if a name
   * needs it (the common case stays a plain field, written directly) */
  int first = 1, quote = 0;
  for (int c = 0; c < m->nc; c++)
    if (d->active[c] && m->contacts[c].name[strcspn(m->contacts[c].name, ",\"\r\n")]) quote = 1;
  if (quote) fputc('"', f);
  for (int c = 0; c < m->nc; c++)
    if (d->active[c]) {
      if (!first) fputc('+', f);
      for (const char *p = m->contacts[c].name; *p; p++) {
        if (quote && *p == '"') fputc('"', f);
        fputc(*p, f);
      }
      if (d->slide[c]) fputs(":slide", f);   /* the mode: it slides (Coulomb) */
      first = 0;
    }
  if (quote) fputc('"', f);
  fputc('\n', f);
  return 0;
}

/* A logged slide or stick: "slide", "stick", or "reverse" (it stuck where
 * its slip stopped but needs more than mu there: it slides back) */
static const char *slide_event_name(const mbd_event *e)
{
  if (e->kind == MBD_EV_SLIDE) return "slide";
  return e->dir ? "reverse" : "stick";
}

/* a contact with slide="coulomb" */
static int has_sliding(const mbd_model *m)
{
  for (int c = 0; c < m->nc; c++)
    if (m->contacts[c].slide) return 1;
  return 0;
}

/* The friction need of the window ending at logged impact i: JSON array */
static void json_window(const rec *r, int i)
{
  const mbd_model *m = r->m;
  int k = 0;
  printf("[");
  for (int c = 0; c < m->nc; c++) {
    const mbd_friction_need *n = &r->need[(size_t)i * (size_t)m->nc + (size_t)c];
    if (!n->has_stance && !n->has_impact) continue;
    if (k++) printf(", ");
    cli_json_friction(stdout, m, c, n);
  }
  printf("]");
}

/* ... and as a text line under its row */
static void text_window(const rec *r, int i)
{
  const mbd_model *m = r->m;
  char b[32];
  int k = 0;
  for (int c = 0; c < m->nc; c++) {
    const mbd_friction_need *n = &r->need[(size_t)i * (size_t)m->nc + (size_t)c];
    if (!n->has_stance && !n->has_impact) continue;
    printf("%s %s", k++ ? ";" : "     friction need:", m->contacts[c].name);
    if (n->has_stance) printf(" stance %s at %.6f s", cli_need_text(n->stance, b, sizeof b), n->t_stance);
    if (n->has_impact) printf("%s impact %s", n->has_stance ? "," : "", cli_need_text(n->impact, b, sizeof b));
  }
  if (k) printf("\n");
}

int cmd_simulate(int argc, char **argv)
{
  cli_opts o;
  int load_rc;
  mbd_model *m;
  mbd_data *d = NULL;
  mbd_sim *sim = NULL;
  mbd_err err;
  mbd_sim_result res;
  cli_file cf = {0};
  rec r = {0};
  cli_record run;
  int rc = 1;
  double *floor_h = NULL;
  int n_floor = 0;
  cli_record_init(&run, "simulate");
  /* --floor h1,h2,...: the floor under the i-th new foothold is h_i higher
   * than the one before (taken out before the common parser) */
  const char *floor_text = NULL;
  {
    int k = 0;
    for (int i = 0; i < argc; i++) {
      if (strcmp(argv[i], "--floor") == 0) {
        if (i + 1 >= argc) {
          cli_error("simulate: option '--floor' needs a value");
          return 2;
        }
        floor_text = argv[++i];
      } else if (strncmp(argv[i], "--floor=", 8) == 0) {
        floor_text = argv[i] + 8;
      } else {
        argv[k++] = argv[i];
      }
    }
    argc = k;
  }
  if (cli_parse(argc, argv, "simulate", "set method dt tol steps tmax out format", &o)) return 2;
  if (floor_text) {
    n_floor = 1;
    for (const char *p = floor_text; *p; p++) n_floor += *p == ',';
    if (n_floor > CLI_MAX_STEPS || !(floor_h = malloc((size_t)n_floor * sizeof(double)))) {
      cli_error("simulate: --floor: too many heights");
      return 2;
    }
    if (cli_parse_vec(floor_text, n_floor, floor_h, "--floor")) {
      free(floor_h);
      return 2;
    }
  }
  if (strcmp(o.format, "csv") == 0) {
    cli_error("simulate: --format is text or json (the trajectory CSV goes to --out)");
    free(floor_h);
    return 2;
  }
  if (o.steps < 0) o.steps = 10;
  if (!(m = cli_load_status(&o, &load_rc))) {
    free(floor_h);
    return load_rc;
  }
  o.gait.sim.energy = 1;
  o.gait.sim.friction = 1;
  if (cli_record_opts(&run, "simulate", m, &o, 0)) goto done;
  if (floor_text) cli_record_add(&run, "floor", "%s", floor_text);
  if (!(d = mbd_data_alloc(m, &err)) || !(sim = mbd_sim_alloc(m, &o.gait.sim, &err)) ||
      !(r.scratch = mbd_data_alloc(m, &err))) {
    cli_error("%s", err.msg);
    goto done;
  }
  if (mbd_initial_state(m, d, &err) != MBD_OK ||
      (n_floor > 0 && (mbd_floor_ahead(m, d, floor_h[0], &err) != MBD_OK ||
                       mbd_sim_set_floor(sim, n_floor - 1, floor_h + 1, &err) != MBD_OK))) {
    cli_error("%s", err.msg);
    goto done;
  }
  r.m = m;
  r.sim = sim;
  r.json = strcmp(o.format, "json") == 0;
  r.text = !r.json;
  if (o.out) {
    if (cli_file_open(&cf, o.out)) goto done;
    r.csv = cf.f;
    char oname[256];
    cli_record_output(o.out, oname, sizeof oname);
    csv_header(m, r.csv);
    cli_record_write(r.csv, &run, oname);   /* after the column names (record.h) */
  }
  mbd_sim_set_observer(sim, observe, &r);
  double tend = o.tmax > 0 ? o.tmax : INFINITY;
  if (r.text)
    printf("simulating %s: %d steps, %s%s\n", m->name, o.steps,
           mbd_integ_name(o.gait.sim.method), o.gait.sim.method == MBD_INTEG_RK4 ? "" : " (adaptive)");
  cli_progress_init(&r.progress, "simulating", o.steps > 0 ? o.steps : 1);
  int src = mbd_sim_run(sim, d, o.steps, tend, &res, &err);
  cli_progress_done(&r.progress);
  if (src == MBD_OK && r.oom) src = mbd_err_set(&err, MBD_ENOMEM, "out of memory logging the impacts");
  const char *outcome = mbd_outcome_name(res.outcome);
  if (res.outcome == MBD_OUT_FAIL && res.fail >= 0) outcome = m->fail_names[res.fail];
  int slip = res.outcome == MBD_OUT_SLIP && res.fail >= 0 && src == MBD_OK;
  /* the trajectory is kept whenever the simulation itself worked (a fall is
   * a result, exit status 3); on an error the old file stays untouched */
  if (src == MBD_OK && r.csv) {
    r.csv = NULL;
    if (cli_file_commit(&cf)) goto done;
  }
  if (r.json) {
    printf("{");
    cli_record_json(stdout, &run, "-", 0);
    printf(", \"model\": ");
    json_str(stdout, m->name);
    printf(", \"outcome\": ");
    json_str(stdout, src == MBD_OK ? outcome : "error");
    if (src != MBD_OK) {
      printf(", \"error\": ");
      json_str(stdout, err.msg);
    }
    printf(", \"t_end\": ");
    json_num(stdout, res.t);
    printf(", \"steps\": [");
    for (int i = 0, k = 0; i < r.n_ev; i++) {
      const mbd_event *e = &r.ev[i];
      if (!e->is_step) continue;
      printf("%s{\"t\": ", k++ ? ", " : "");
      json_num(stdout, e->t);
      printf(", \"event\": ");
      json_str(stdout, m->contacts[e->contact].name);
      printf(", \"impulse\": ");
      json_num(stdout, e->impulse);
      printf(", \"step_length\": ");
      json_num(stdout, e->step_length);
      printf(", \"period\": ");
      json_num(stdout, e->period);
      printf(", \"energy_loss\": ");
      json_num(stdout, e->energy_loss);
      printf(", \"energy_drift\": ");
      json_num(stdout, e->drift);
      printf(", \"friction\": ");
      json_window(&r, i);
      printf("}");
    }
    /* the other impacts (a knee striking its stop), in time order */
    printf("], \"impacts\": [");
    for (int i = 0, k = 0; i < r.n_ev; i++) {
      const mbd_event *e = &r.ev[i];
      const mbd_contact *c = &m->contacts[e->contact];
      if (e->is_step) continue;
      printf("%s{\"t\": ", k++ ? ", " : "");
      json_num(stdout, e->t);
      printf(", \"event\": ");
      json_str(stdout, c->name);
      printf(", \"contact\": \"%s\", \"impulse\": ", c->kind == MBD_CONTACT_STOP ? "stop" : "circle");
      json_num(stdout, e->impulse);
      printf(", \"impulse_unit\": \"%s\", \"energy_loss\": ", cli_impulse_unit(c));
      json_num(stdout, e->energy_loss);
      printf(", \"energy_drift\": ");
      json_num(stdout, e->drift);
      printf(", \"friction\": ");
      json_window(&r, i);
      printf("}");
    }
    printf("], \"energy_drift_max\": ");
    json_num(stdout, res.drift_max);
    /* the run's friction need per foot; a slip names the contact and the time */
    printf(", \"friction_need\": [");
    for (int c = 0, k = 0; c < m->nc && src == MBD_OK; c++) {
      mbd_friction_need n;
      if (mbd_sim_friction(sim, c, 1, &n) != MBD_OK || (!n.has_stance && !n.has_impact)) continue;
      if (k++) printf(", ");
      cli_json_friction(stdout, m, c, &n);
    }
    printf("]");
    if (r.n_sl > 0 || has_sliding(m)) {
      /* Coulomb sliding: when each contact slid and stuck */
      printf(", \"sliding\": [");
      for (int i = 0; i < r.n_sl; i++) {
        const mbd_event *e = &r.sl[i];
        printf("%s{\"contact\": ", i ? ", " : "");
        json_str(stdout, m->contacts[e->contact].name);
        printf(", \"t\": ");
        json_num(stdout, e->t);
        printf(", \"event\": \"%s\", \"direction\": %d}", slide_event_name(e), e->dir);
      }
      printf("]");
    }
    if (slip) {
      printf(", \"slip\": {\"contact\": ");
      json_str(stdout, m->contacts[res.fail].name);
      printf(", \"t\": ");
      json_num(stdout, res.t);
      printf(", \"at\": \"%s\"}", res.slip_impact ? "impact" : "stance");
    }
    printf("}\n");
  } else {
    printf("%4s %12s %8s %12s %12s %12s %12s %10s\n", "step", "t [s]", "foot", "impulse [Ns]",
           "length [m]", "period [s]", "E lost [J]", "drift [J]");
    for (int i = 0, k = 0; i < r.n_ev; i++) {
      const mbd_event *e = &r.ev[i];
      const mbd_contact *c = &m->contacts[e->contact];
      if (e->is_step)
        printf("%4d %12.6f %8s %12.6f %12.6f %12.6f %12.4e %10.2e\n", ++k, e->t, c->name, e->impulse,
               e->step_length, e->period, e->energy_loss, e->drift);
      else   /* another impact: no step length or period; a stop's impulse in N m s */
        printf("%4s %12.6f %8s %12.6f %12s %12s %12.4e %10.2e  %s, impulse [%s]\n", "-", e->t, c->name,
               e->impulse, "-", "-", e->energy_loss, e->drift,
               c->kind == MBD_CONTACT_STOP ? "stop" : "no step", cli_impulse_unit(c));
      text_window(&r, i);
    }
    for (int i = 0; i < r.n_sl; i++) {
      const mbd_event *e = &r.sl[i];
      printf("%s %s %s at t = %.6f s", i ? ";" : "sliding:", m->contacts[e->contact].name,
             slide_event_name(e), e->t);
      if (e->dir) printf(" (slip %s)", e->dir > 0 ? "+" : "-");
      if (i == r.n_sl - 1) printf("\n");
    }
    if (src == MBD_OK) {
      char b1[32], b2[32];
      for (int c = 0; c < m->nc; c++) {
        mbd_friction_need n;
        if (mbd_sim_friction(sim, c, 1, &n) != MBD_OK || (!n.has_stance && !n.has_impact)) continue;
        printf("friction need of %s over the run: stance max %s, impact max %s", m->contacts[c].name,
               n.has_stance ? cli_need_text(n.stance, b1, sizeof b1) : "-",
               n.has_impact ? cli_need_text(n.impact, b2, sizeof b2) : "-");
        if (isfinite(n.mu)) printf(" (mu = %g)", n.mu);
        printf("\n");
      }
    }
    mbd_friction_need sn = {0};
    if (slip) mbd_sim_friction(sim, res.fail, 1, &sn);
    if (slip)
      printf("outcome: slip of %s at t = %.6f s (%s: the friction need exceeds mu = %g) after %d "
             "steps\n", m->contacts[res.fail].name, res.t,
             res.slip_impact ? "at the impact, |P_t|/P_n" : "in stance, |F_t|/F_n",
             sn.mu,
             res.steps);
    else if (src != MBD_OK) printf("outcome: error: %s\n", err.msg);
    else printf("outcome: %s at t = %.6f s after %d steps; max energy drift %.3e J\n", outcome,
                res.t, res.steps, res.drift_max);
    if (o.out && src == MBD_OK) printf("trajectory written to %s\n", o.out);
  }
  if (src != MBD_OK) {
    cli_error("%s", err.msg);
    goto done;
  }
  rc = (res.outcome == MBD_OUT_COMPLETED) ? 0 : 3;
done:
  if (r.csv) cli_file_abort(&cf);
  free(floor_h);
  free(r.ev);
  free(r.sl);
  free(r.need);
  cli_record_free(&run);
  mbd_data_free(r.scratch);
  mbd_sim_free(sim);
  mbd_data_free(d);
  mbd_model_free(m);
  return rc;
}
