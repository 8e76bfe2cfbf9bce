/* mbd-run/cmd_sweep.c — `mbd-run sweep`: the fixed point followed along a
 * parameter, its eigenvalues and stability per point, and the bifurcations
 * (fold, flip, Neimark–Sacker) located between points. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "mbd-run/cli.h"

typedef struct progress {
  int tty;
} progress;

static int show(void *ctx, int i, int n, const mbd_sweep_point *pt)
{
  progress *p = ctx;
  (void)pt;
  if (p->tty) {
    int w = 40, k = (i + 1) * w / n;
    fprintf(stderr, "\r[%.*s%*s] %d/%d", k, "########################################", w - k, "", i + 1, n);
    if (i + 1 == n) fputc('\n', stderr);
  }
  return 0;
}

static void write_csv(FILE *f, const mbd_model *m, const char *pname, int nv, const mbd_sweep_point *pts, int n)
{
  char nb[160];
  fprintf(f, "%s,ok", pname);
  for (int i = 0; i < nv; i++) fprintf(f, ",%s", mbd_model_state_name(m, m->section.indep[i], nb, sizeof nb));
  for (int i = 0; i < nv; i++) fprintf(f, ",re%d,im%d", i + 1, i + 1);
  fprintf(f, ",max_abs,stable,iterations,step_period,step_length,speed\n");
  for (int k = 0; k < n; k++) {
    const mbd_sweep_point *p = &pts[k];
    fprintf(f, "%.12g,%d", p->param, p->ok);
    for (int i = 0; i < nv; i++) {
      if (p->ok) fprintf(f, ",%.12g", p->v[i]);
      else fprintf(f, ",");
    }
    for (int i = 0; i < nv; i++) {
      if (p->ok) fprintf(f, ",%.10g,%.10g", p->re[i], p->im[i]);
      else fprintf(f, ",,");
    }
    if (p->ok)
      fprintf(f, ",%.10g,%d,%d,%.10g,%.10g,%.10g\n", p->max_abs, p->stable, p->iterations, p->period,
              p->length, p->period > 0 ? p->length / p->period : 0.0);
    else
      fprintf(f, ",,,,,,\n");
  }
}

int cmd_sweep(int argc, char **argv)
{
  cli_opts o;
  mbd_model *m;
  mbd_gait *g = NULL;
  mbd_err err;
  mbd_sweep_point *pts = NULL;
  mbd_bifurcation bifs[32];
  int nb = 0, rc = 1, ip, nv;
  double v[MBD_GAIT_MAX_NV];
  char nbuf[160];
  if (cli_parse(argc, argv, "sweep",
                "set method dt tol format guess jacobian map-steps max-iter param from to points out", &o))
    return 2;
  if (!o.param || !o.have_from || !o.have_to) {
    cli_error("sweep: --param NAME --from A --to B are required");
    return 2;
  }
  if (o.points == 0) o.points = 11;
  if (!(m = cli_load(&o))) return 1;
  ip = mbd_model_find_p(m, o.param);
  if (ip < 0) {
    cli_error("sweep: %s has no (free) parameter named '%s'", m->file, o.param);
    goto done;
  }
  if (!(g = mbd_gait_alloc(m, &o.gait, &err))) {
    cli_error("%s", err.msg);
    goto done;
  }
  nv = mbd_gait_nv(g);
  if (o.have_vec) {
    if (cli_parse_vec(o.vec, nv, v, "--guess")) { rc = 2; goto done; }
  } else if (mbd_gait_initial_v(g, v, &err) != MBD_OK) {
    cli_error("%s", err.msg);
    goto done;
  }
  pts = calloc((size_t)o.points, sizeof *pts);
  if (!pts) {
    cli_error("out of memory");
    goto done;
  }
  progress pr = {isatty(2)};
  if (mbd_gait_sweep(g, ip, o.from, o.to, o.points, v, pts, bifs, 32, &nb, show, &pr, &err) != MBD_OK) {
    cli_error("%s", err.msg);
    goto done;
  }
  int json = strcmp(o.format, "json") == 0, csv = strcmp(o.format, "csv") == 0;
  if (o.out) {
    cli_file cf;
    if (cli_file_open(&cf, o.out)) goto done;
    write_csv(cf.f, m, o.param, nv, pts, o.points);
    if (cli_file_commit(&cf)) goto done;
  }
  if (csv) {
    write_csv(stdout, m, o.param, nv, pts, o.points);
  } else if (json) {
    printf("{\"model\": ");
    json_str(stdout, m->name);
    printf(", \"param\": ");
    json_str(stdout, o.param);
    printf(", \"independent\": [");
    for (int i = 0; i < nv; i++) {
      printf("%s", i ? ", " : "");
      json_str(stdout, mbd_model_state_name(m, m->section.indep[i], nbuf, sizeof nbuf));
    }
    printf("], \"points\": [");
    for (int k = 0; k < o.points; k++) {
      const mbd_sweep_point *p = &pts[k];
      printf("%s{\"param\": ", k ? ", " : "");
      json_num(stdout, p->param);
      printf(", \"ok\": %s", p->ok ? "true" : "false");
      if (p->ok) {
        printf(", \"fixed_point\": [");
        for (int i = 0; i < nv; i++) { printf("%s", i ? ", " : ""); json_num(stdout, p->v[i]); }
        printf("], \"eigenvalues\": [");
        for (int i = 0; i < nv; i++) {
          printf("%s[", i ? ", " : "");
          json_num(stdout, p->re[i]);
          printf(", ");
          json_num(stdout, p->im[i]);
          printf("]");
        }
        printf("], \"max_abs_eigenvalue\": ");
        json_num(stdout, p->max_abs);
        printf(", \"stable\": %s, \"step_period\": ", p->stable ? "true" : "false");
        json_num(stdout, p->period);
        printf(", \"step_length\": ");
        json_num(stdout, p->length);
        printf(", \"speed\": ");
        json_num(stdout, p->period > 0 ? p->length / p->period : 0.0);
      }
      printf("}");
    }
    printf("], \"bifurcations\": [");
    for (int k = 0; k < nb; k++) {
      printf("%s{\"type\": ", k ? ", " : "");
      json_str(stdout, mbd_bif_name(bifs[k].kind));
      printf(", \"param\": ");
      json_num(stdout, bifs[k].param);
      printf("}");
    }
    printf("]}\n");
  } else {
    printf("%12s", o.param);
    for (int i = 0; i < nv; i++) printf(" %12s", mbd_model_state_name(m, m->section.indep[i], nbuf, sizeof nbuf));
    printf(" %10s %8s %10s %10s\n", "max|lam|", "stable", "period", "length");
    for (int k = 0; k < o.points; k++) {
      const mbd_sweep_point *p = &pts[k];
      printf("%12.6g", p->param);
      if (!p->ok) {
        printf("  no fixed point found\n");
        continue;
      }
      for (int i = 0; i < nv; i++) printf(" %12.8f", p->v[i]);
      printf(" %10.6f %8s %10.6f %10.6f\n", p->max_abs, p->stable ? "yes" : "no", p->period, p->length);
    }
    for (int k = 0; k < nb; k++)
      printf("bifurcation: %s at %s = %.10g\n", mbd_bif_name(bifs[k].kind), o.param, bifs[k].param);
  }
  rc = 0;
done:
  free(pts);
  mbd_gait_free(g);
  mbd_model_free(m);
  return rc;
}
