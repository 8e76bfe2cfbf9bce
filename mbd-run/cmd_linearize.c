/* mbd-run/cmd_linearize.c — `mbd-run linearize`: the exact Jacobian of the
 * reduced vector field about a steady motion, its eigenvalues, and along a
 * parameter the eigenvalues and the stability changes
 * (libmbd/gait/linear.h). */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "mbd-run/cli.h"
#include "mbd-run/record.h"

#define MAX_CROSS 64
#define MAX_N_INT 100000

typedef struct lin_args {
  const char *coords, *rates, *hold;
  int n_int, have_n, vectors;
  double zero_tol;
} lin_args;

/* an error: the message on stderr, and with --format json the JSON error
 * object on stdout */
static void fail(int json, int code, const char *msg)
{
  cli_error("%s", msg);
  if (json) cli_json_error("linearize", code, msg);
}

static void fail_usage(int json, const char *fmt, const char *a, const char *b)
{
  char msg[MBD_ERR_MSG_SIZE];
  snprintf(msg, sizeof msg, fmt, a, b);
  fail(json, MBD_EINVAL, msg);
}

/* the model's coordinate names, for a message */
static void coord_list(const mbd_model *m, char *buf, size_t size)
{
  size_t k = 0;
  buf[0] = '\0';
  for (int i = 0; i < m->nq && k + 1 < size; i++) {
    int w = snprintf(buf + k, size - k, "%s%s", i ? ", " : "", m->q_names[i]);
    if (w < 0) break;
    k += (size_t)w;
  }
}

/* "a,b',c" into indices: kind 0 coordinates (no prime), 1 rates (a prime
 * optional), 2 either (into [q | qd], a prime for a rate). */
static int parse_names(const mbd_model *m, const char *opt, const char *text, int kind, int *idx,
                       int *n, int json)
{
  char buf[4096], names[2048];
  *n = 0;
  if (strlen(text) >= sizeof buf) {
    fail_usage(json, "linearize: %s: the list is too long%s", opt, "");
    return -1;
  }
  strcpy(buf, text);
  for (char *p = buf, *e; p; p = e) {
    e = strchr(p, ',');
    if (e) *e++ = '\0';
    while (*p == ' ') p++;
    size_t len = strlen(p);
    while (len > 0 && p[len - 1] == ' ') p[--len] = '\0';
    int prime = len > 0 && p[len - 1] == '\'';
    char nm[512];
    snprintf(nm, sizeof nm, "%.*s", (int)(len - (size_t)prime), p);
    int j = mbd_model_find_q(m, nm);
    if (j < 0 || len == 0) {
      char msg[MBD_ERR_MSG_SIZE], q[160];
      coord_list(m, names, sizeof names);
      cli_text_quote(p, q, sizeof q);
      snprintf(msg, sizeof msg, "linearize: %s: '%s' is no coordinate of %s (its coordinates: %s)", opt, q,
               m->name, names);
      fail(json, MBD_ENAME, msg);
      return -1;
    }
    if (kind == 0 && prime) {
      char msg[MBD_ERR_MSG_SIZE];
      snprintf(msg, sizeof msg, "linearize: %s: '%s' is a rate: --coords names coordinates, --rates their rates",
               opt, p);
      fail(json, MBD_EINVAL, msg);
      return -1;
    }
    if (*n >= 2 * m->nq) {
      fail_usage(json, "linearize: %s: more names than the model has %s", opt, "variables");
      return -1;
    }
    idx[(*n)++] = kind == 2 && prime ? m->nq + j : j;
  }
  return 0;
}

static void print_eig(const double *re, const double *im, int i)
{
  if (im[i] == 0.0) printf("  %16.10f\n", re[i]);
  else printf("  %16.10f %+16.10fi\n", re[i], im[i]);
}

static void json_names(const mbd_model *m, int n, const int *idx)
{
  char nb[160];
  printf("[");
  for (int i = 0; i < n; i++) {
    printf("%s", i ? ", " : "");
    json_str(stdout, mbd_model_state_name(m, idx[i], nb, sizeof nb));
  }
  printf("]");
}

static void json_eigs(int n, const double *re, const double *im)
{
  printf("[");
  for (int i = 0; i < n; i++) {
    printf("%s[", i ? ", " : "");
    json_num(stdout, re[i]);
    printf(", ");
    json_num(stdout, im[i]);
    printf("]");
  }
  printf("]");
}

/* the model, the active contacts, the roles of every variable; path: the
 * model file as the record names it (a rerun gives the original's) */
static void json_head(const cli_record *rec, const mbd_model *m, mbd_lin *L, const char *path)
{
  char nb[160];
  const unsigned char *roles = mbd_lin_roles(L);
  const mbd_data *d = mbd_lin_data(L);
  printf("{");
  cli_record_json(stdout, rec, "-", 0);
  printf(", \"command\": \"linearize\", \"model\": ");
  json_str(stdout, m->name);
  printf(", \"file\": ");
  json_str(stdout, path);
  printf(", \"active\": [");
  for (int c = 0, k = 0; c < m->nc; c++)
    if (d->active[c]) {
      printf("%s", k++ ? ", " : "");
      json_str(stdout, m->contacts[c].name);
    }
  printf("], \"state\": ");
  json_names(m, mbd_lin_dim(L), mbd_lin_state_index(L));
  printf(", \"roles\": {");
  for (int i = 0; i < 2 * m->nq; i++) {
    printf("%s", i ? ", " : "");
    json_str(stdout, mbd_model_state_name(m, i, nb, sizeof nb));
    printf(": ");
    json_str(stdout, mbd_lin_role_name((mbd_lin_role)roles[i]));
  }
  printf("}");
}

static void text_roles(const mbd_model *m, mbd_lin *L)
{
  char nb[160], nb2[160];
  const unsigned char *roles = mbd_lin_roles(L);
  const mbd_data *d = mbd_lin_data(L);
  printf("  %-14s %18s  %-10s %-15s %18s  %s\n", "coordinate", "value", "role", "rate", "value", "role");
  for (int j = 0; j < m->nq; j++)
    printf("  %-14s %18.12g  %-10s %-15s %18.12g  %s\n", mbd_model_state_name(m, j, nb, sizeof nb), d->q[j],
           mbd_lin_role_name((mbd_lin_role)roles[j]), mbd_model_state_name(m, m->nq + j, nb2, sizeof nb2),
           d->qd[j], mbd_lin_role_name((mbd_lin_role)roles[m->nq + j]));
}

static const char *active_text(const mbd_model *m, const mbd_data *d, char *buf, size_t size)
{
  size_t k = 0;
  buf[0] = '\0';
  for (int c = 0; c < m->nc && k + 1 < size; c++)
    if (d->active[c]) {
      int w = snprintf(buf + k, size - k, "%s%s", k ? ", " : "", m->contacts[c].name);
      if (w < 0) break;
      k += (size_t)w;
    }
  if (!k) snprintf(buf, size, "none");
  return buf;
}

static const char *verdict_text(const mbd_lin_result *r, char *buf, size_t size)
{
  if (!r->steady) snprintf(buf, size, "none: not a steady motion (max |F| = %.3e)", r->residual);
  else if (r->stability == MBD_LIN_STABLE) snprintf(buf, size, "asymptotically stable (every Re < -%.1e)", r->tol);
  else if (r->stability == MBD_LIN_NEUTRAL)
    snprintf(buf, size, "not asymptotically stable: %d eigenvalue%s with |Re| <= %.1e, none above", r->n_neutral,
             r->n_neutral == 1 ? "" : "s", r->tol);
  else
    snprintf(buf, size, "unstable: %d eigenvalue%s with Re > %.1e", r->n_unstable, r->n_unstable == 1 ? "" : "s",
             r->tol);
  return buf;
}

static void write_csv(FILE *f, const cli_record *rec, const char *output, const char *param, int n,
                      int npts, const double *pv, const double *re, const double *im,
                      const unsigned char *st, const double *res)
{
  cli_csv_field(f, param);
  for (int i = 0; i < n; i++) fprintf(f, ",re_%d,im_%d", i + 1, i + 1);
  fprintf(f, ",max_re,stability,residual\n");
  cli_record_write(f, rec, output);   /* after the column names (record.h) */
  for (int k = 0; k < npts; k++) {
    fprintf(f, "%.17g", pv[k]);
    for (int i = 0; i < n; i++) fprintf(f, ",%.17g,%.17g", re[(size_t)k * n + i], im[(size_t)k * n + i]);
    fprintf(f, ",%.17g,", re[(size_t)k * n]);
    cli_csv_field(f, mbd_lin_stability_name((mbd_lin_stability)st[k]));
    fprintf(f, ",%.17g\n", res[k]);
  }
}

int cmd_linearize(int argc, char **argv)
{
  cli_opts o;
  lin_args la = {NULL, NULL, NULL, 20, 0, 0, 0.0};
  mbd_lin_opts lo;
  mbd_model *m = NULL;
  mbd_lin *L = NULL;
  mbd_err err;
  int rc = 1, json, csv, load_rc, have_rec = 0;
  cli_record rec;
  int *coords = NULL, *rates = NULL, ns = -1, nr = -1;
  unsigned char *hold = NULL;
  double *pv = NULL, *re = NULL, *im = NULL, *res = NULL;
  unsigned char *st = NULL;
  char nb[160], buf[512];
  mbd_lin_opts_default(&lo);
  /* the options of this command alone are taken out before the common parser */
  {
    int k = 0;
    for (int i = 0; i < argc; i++) {
      const char *a = argv[i];
      const char *names[] = {"--coords", "--rates", "--hold", "--n", "--zero-tol", "-o"};
      int which = -1;
      const char *val = NULL;
      for (int w = 0; w < 6; w++) {
        size_t len = strlen(names[w]);
        if (strcmp(a, names[w]) == 0) {
          which = w;
          if (i + 1 >= argc) {
            cli_error("linearize: option '%s' needs a value", a);
            return 2;
          }
          val = argv[++i];
        } else if (strncmp(a, names[w], len) == 0 && a[len] == '=') {
          which = w;
          val = a + len + 1;
        }
        if (which >= 0) break;
      }
      if (strcmp(a, "--vectors") == 0) {
        la.vectors = 1;
        continue;
      }
      if (which < 0) {
        argv[k++] = argv[i];
        continue;
      }
      char *end;
      switch (which) {
      case 0: la.coords = val; break;
      case 1: la.rates = val; break;
      case 2: la.hold = val; break;
      case 3: {
        long v = strtol(val, &end, 10);
        if (*val == '\0' || *end || v < 1 || v > MAX_N_INT) {
          cli_error("linearize: --n %s: expected an integer in [1, %d]", val, MAX_N_INT);
          return 2;
        }
        la.n_int = (int)v;
        la.have_n = 1;
        break;
      }
      case 4:
        la.zero_tol = strtod(val, &end);
        if (*val == '\0' || *end || !(la.zero_tol > 0.0 && la.zero_tol <= 1e-2)) {
          cli_error("linearize: --zero-tol %s: expected 0 < R <= 1e-2", val);
          return 2;
        }
        lo.zero_tol = la.zero_tol;
        break;
      case 5:
        argv[k++] = "--out";
        argv[k++] = (char *)val;
        break;
      }
    }
    argc = k;
  }
  if (cli_parse(argc, argv, "linearize", "set format at param from to out", &o) ||
      cli_format_ok(&o, "linearize", "text json csv"))
    return 2;
  json = strcmp(o.format, "json") == 0;
  csv = strcmp(o.format, "csv") == 0;
  if (o.param && (!o.have_from || !o.have_to)) {
    fail_usage(json, "linearize: --param %s needs --from A and --to B%s", o.param, "");
    return 2;
  }
  if (!o.param && (o.have_from || o.have_to || la.have_n || o.out || csv)) {
    fail_usage(json, "linearize: %s belongs to a parameter run (--param P --from A --to B)%s",
               la.have_n ? "--n" : o.out ? "--out" : csv ? "--format csv" : o.have_from ? "--from" : "--to", "");
    return 2;
  }
  if (o.param && o.from == o.to) {
    fail_usage(json, "linearize: --from and --to are the same value: no range%s%s", "", "");
    return 2;
  }
  if (o.param && la.vectors) {
    fail_usage(json, "linearize: --vectors is for one point, not a parameter run%s%s", "", "");
    return 2;
  }
  if (o.out && cli_file_check(o.out)) return 1;   /* before the work */
  if (!(m = cli_load_as(&o, json ? "linearize" : NULL, &load_rc))) return load_rc;
  cli_record_init(&rec, "linearize");
  have_rec = 1;
  if (cli_record_opts(&rec, "linearize", m, &o, 0)) goto done;
  {
    char g[32];
    cli_record_add(&rec, "coords", "%s", la.coords ? la.coords : "default");
    cli_record_add(&rec, "rates", "%s", la.rates ? la.rates : "default");
    cli_record_add(&rec, "hold", "%s", la.hold ? la.hold : "none");
    cli_record_add(&rec, "zero_tol", "%s", cli_record_g(lo.zero_tol, g));
    cli_record_add(&rec, "steady_tol", "%s", cli_record_g(lo.steady_tol, g));
    cli_record_add(&rec, "param_tol", "%s", cli_record_g(lo.param_tol, g));
    cli_record_add(&rec, "vectors", "%d", la.vectors);
    if (o.param) {
      cli_record_add(&rec, "param", "%s", o.param);
      cli_record_add(&rec, "from", "%s", cli_record_g(o.from, g));
      cli_record_add(&rec, "to", "%s", cli_record_g(o.to, g));
      cli_record_add(&rec, "n", "%d", la.n_int);
    }
  }
  rc = 2;
  coords = calloc(2 * (size_t)m->nq + 1, sizeof *coords);
  rates = calloc(2 * (size_t)m->nq + 1, sizeof *rates);
  hold = calloc(2 * (size_t)m->nq + 1, 1);
  if (!coords || !rates || !hold) {
    fail(json, MBD_ENOMEM, "out of memory");
    rc = 1;
    goto done;
  }
  if (la.coords && parse_names(m, "--coords", la.coords, 0, coords, &ns, json)) goto done;
  if (la.rates && parse_names(m, "--rates", la.rates, 1, rates, &nr, json)) goto done;
  if (la.hold) {
    int nh, *hi = calloc(2 * (size_t)m->nq + 1, sizeof *hi);
    if (!hi || parse_names(m, "--hold", la.hold, 2, hi, &nh, json)) {
      free(hi);
      goto done;
    }
    for (int i = 0; i < nh; i++) hold[hi[i]] = 1;
    free(hi);
  }
  int ip = -1;
  if (o.param && (ip = mbd_model_find_p(m, o.param)) < 0) {
    char msg[MBD_ERR_MSG_SIZE], q[160];
    cli_text_quote(o.param, q, sizeof q);
    snprintf(msg, sizeof msg, "linearize: --param: %s has no parameter named '%s'", m->file, q);
    fail(json, MBD_ENAME, msg);
    goto done;
  }
  if (!(L = mbd_lin_alloc(m, &lo, &err))) {
    fail(json, err.code, err.msg);
    rc = 1;
    goto done;
  }
  if (mbd_lin_set_assign(L, o.have_vec ? o.vec : NULL, &err) != MBD_OK) {
    mbd_err_prefix(&err, "linearize: --at: ");
    fail(json, err.code, err.msg);
    goto done;
  }
  rc = 1;
  if (!o.param) {
    /* one point */
    mbd_lin_result r;
    int cr = mbd_lin_point(L, &err);
    if (cr == MBD_ENONFINITE) rc = 2;   /* a value of --at */
    if (cr == MBD_OK) {
      cr = mbd_lin_choose(L, ns, coords, nr, rates, la.hold ? hold : NULL, &err);
      if (cr == MBD_EINVAL) rc = 2;     /* the --coords / --rates / --hold given */
    }
    if (cr == MBD_OK) cr = mbd_lin_eval(L, la.vectors, &r, &err);
    if (cr != MBD_OK) {
      fail(json, err.code, err.msg);
      goto done;
    }
    int n = r.n;
    const int *sidx = mbd_lin_state_index(L);
    const mbd_data *d = mbd_lin_data(L);
    if (json) {
      json_head(&rec, m, L, cli_record_get(&rec, "model_file") ? cli_record_get(&rec, "model_file") : cli_model_path(&o));
      printf(", \"point\": {");
      for (int i = 0; i < 2 * m->nq; i++) {
        printf("%s", i ? ", " : "");
        json_str(stdout, mbd_model_state_name(m, i, nb, sizeof nb));
        printf(": ");
        json_num(stdout, d->q[i]);
      }
      printf("}, \"z\": [");
      for (int i = 0; i < n; i++) {
        printf("%s", i ? ", " : "");
        json_num(stdout, r.z[i]);
      }
      printf("], \"field\": [");
      for (int i = 0; i < n; i++) {
        printf("%s", i ? ", " : "");
        json_num(stdout, r.F[i]);
      }
      printf("], \"residual\": ");
      json_num(stdout, r.residual);
      printf(", \"steady\": %s, \"jacobian\": [", r.steady ? "true" : "false");
      for (int i = 0; i < n; i++) {
        printf("%s[", i ? ", " : "");
        for (int j = 0; j < n; j++) {
          printf("%s", j ? ", " : "");
          json_num(stdout, r.J[i + (size_t)j * n]);
        }
        printf("]");
      }
      printf("], \"eigenvalues\": ");
      json_eigs(n, r.re, r.im);
      if (r.vecs) {
        printf(", \"eigenvectors\": [");
        for (int k = 0; k < n; k++) {
          /* a pair: columns k (real part) and k+1 (imaginary part) for Im > 0;
           * its partner is the conjugate */
          int c0 = k, conj = 0;
          if (r.im[k] < 0) {
            c0 = k - 1;
            conj = 1;
          }
          printf("%s[", k ? ", " : "");
          for (int i = 0; i < n; i++) {
            double a = r.vecs[(size_t)c0 * n + i], b = r.im[k] != 0 ? r.vecs[(size_t)(c0 + 1) * n + i] : 0.0;
            printf("%s[", i ? ", " : "");
            json_num(stdout, a);
            printf(", ");
            json_num(stdout, conj ? -b : b);
            printf("]");
          }
          printf("]");
        }
        printf("]");
      }
      printf(", \"tol\": ");
      json_num(stdout, r.tol);
      printf(", \"max_real\": ");
      json_num(stdout, r.max_re);
      printf(", \"unstable\": %d, \"neutral\": %d, \"stability\": ", r.n_unstable, r.n_neutral);
      if (r.steady) json_str(stdout, mbd_lin_stability_name(r.stability));
      else printf("null");
      printf(", \"stable\": %s}\n", !r.steady ? "null" : r.stability == MBD_LIN_STABLE ? "true" : "false");
    } else {
      printf("linearisation of %s about %s (active contacts, those of <initial>: %s)\n", m->name,
             o.have_vec ? "the given state" : "its <initial> state", active_text(m, d, buf, sizeof buf));
      text_roles(m, L);
      printf("state z = (");
      for (int i = 0; i < n; i++) printf("%s%s", i ? ", " : "", mbd_model_state_name(m, sidx[i], nb, sizeof nb));
      printf(")\nfield F(z) = (");
      for (int i = 0; i < n; i++) printf("%s%.10g", i ? ", " : "", r.F[i]);
      printf(")%s\n", r.steady ? "  (steady)" : "");
      printf("Jacobian dF/dz (exact):\n");
      for (int i = 0; i < n; i++) {
        printf("  %-14s", mbd_model_state_name(m, sidx[i], nb, sizeof nb));
        for (int j = 0; j < n; j++) printf(" %14.8g", r.J[i + (size_t)j * n]);
        printf("\n");
      }
      printf("eigenvalues:\n");
      for (int i = 0; i < n; i++) {
        print_eig(r.re, r.im, i);
        if (r.vecs) {
          int c0 = r.im[i] < 0 ? i - 1 : i;
          double sg = r.im[i] < 0 ? -1.0 : 1.0;
          printf("    vector:");
          for (int k = 0; k < n; k++) {
            double a = r.vecs[(size_t)c0 * n + k], b = r.im[i] != 0 ? sg * r.vecs[(size_t)(c0 + 1) * n + k] : 0;
            if (r.im[i] != 0) printf(" %s %.6g%+.6gi", mbd_model_state_name(m, sidx[k], nb, sizeof nb), a, b);
            else printf(" %s %.6g", mbd_model_state_name(m, sidx[k], nb, sizeof nb), a);
          }
          printf("\n");
        }
      }
      printf("verdict: %s\n", verdict_text(&r, buf, sizeof buf));
    }
    rc = 0;
    goto done;
  }
  /* along the parameter */
  {
    int npts = la.n_int + 1, n_cross = 0, n;
    mbd_lin_crossing cross[MAX_CROSS];
    pv = calloc((size_t)npts, sizeof *pv);
    res = calloc((size_t)npts, sizeof *res);
    st = calloc((size_t)npts, 1);
    re = calloc((size_t)npts * 2 * (size_t)m->nq + 1, sizeof *re);
    im = calloc((size_t)npts * 2 * (size_t)m->nq + 1, sizeof *im);
    if (!pv || !res || !st || !re || !im) {
      fail(json, MBD_ENOMEM, "out of memory");
      goto done;
    }
    for (int k = 0; k < npts; k++) pv[k] = k == la.n_int ? o.to : o.from + (o.to - o.from) * (double)k / la.n_int;
    int cr = mbd_lin_param_run(L, ip, o.from, o.to, la.n_int, ns, coords, nr, rates, la.hold ? hold : NULL, re,
                               im, st, res, cross, MAX_CROSS, &n_cross, NULL, NULL, &err);
    if (cr != MBD_OK) {
      if (cr == MBD_EINVAL && strstr(err.msg, "state variable")) rc = 2;
      fail(json, err.code, err.msg);
      goto done;
    }
    n = mbd_lin_dim(L);
    /* the roles and active contacts of the first value */
    mbd_lin_data(L)->p[ip] = o.from;
    if (mbd_lin_point(L, &err) != MBD_OK) {
      fail(json, err.code, err.msg);
      goto done;
    }
    if (o.out) {
      cli_file cf;
      if (cli_file_open(&cf, o.out)) goto done;
      char outname[4096];
      cli_record_output(o.out, outname, sizeof outname);
      write_csv(cf.f, &rec, outname, o.param, n, npts, pv, re, im, st, res);
      if (cli_file_commit(&cf)) goto done;
    }
    if (csv) {
      write_csv(stdout, &rec, "-", o.param, n, npts, pv, re, im, st, res);
    } else if (json) {
      json_head(&rec, m, L, cli_record_get(&rec, "model_file") ? cli_record_get(&rec, "model_file") : cli_model_path(&o));
      printf(", \"param\": ");
      json_str(stdout, o.param);
      printf(", \"from\": ");
      json_num(stdout, o.from);
      printf(", \"to\": ");
      json_num(stdout, o.to);
      printf(", \"n\": %d, \"points\": [", la.n_int);
      for (int k = 0; k < npts; k++) {
        printf("%s{\"param\": ", k ? ", " : "");
        json_num(stdout, pv[k]);
        printf(", \"eigenvalues\": ");
        json_eigs(n, re + (size_t)k * n, im + (size_t)k * n);
        printf(", \"max_real\": ");
        json_num(stdout, re[(size_t)k * n]);
        printf(", \"residual\": ");
        json_num(stdout, res[k]);
        printf(", \"steady\": %s, \"stability\": ", res[k] <= lo.steady_tol ? "true" : "false");
        if (res[k] <= lo.steady_tol) json_str(stdout, mbd_lin_stability_name((mbd_lin_stability)st[k]));
        else printf("null");
        printf("}");
      }
      printf("], \"crossings\": [");
      for (int k = 0; k < n_cross; k++) {
        printf("%s{\"param\": ", k ? ", " : "");
        json_num(stdout, cross[k].param);
        printf(", \"kind\": ");
        json_str(stdout, mbd_lin_cross_name(cross[k].kind));
        printf(", \"frequency\": ");
        json_num(stdout, cross[k].freq);
        printf(", \"real_part\": \"%s\", \"between\": [", cross[k].to_unstable ? "to_positive" : "to_negative");
        json_num(stdout, pv[cross[k].index - 1]);
        printf(", ");
        json_num(stdout, pv[cross[k].index]);
        printf("]}");
      }
      printf("]}\n");
    } else {
      const int *sidx = mbd_lin_state_index(L);
      printf("eigenvalues of %s linearised about %s along %s (active contacts: %s)\nstate z = (", m->name,
             o.have_vec ? "the given state" : "its <initial> state", o.param,
             active_text(m, mbd_lin_data(L), buf, sizeof buf));
      for (int i = 0; i < n; i++) printf("%s%s", i ? ", " : "", mbd_model_state_name(m, sidx[i], nb, sizeof nb));
      printf(")\n%14s  %-27s  %s\n", o.param, "stability", "eigenvalues (by real part)");
      for (int k = 0; k < npts; k++) {
        const char *sn = res[k] <= lo.steady_tol ? mbd_lin_stability_name((mbd_lin_stability)st[k])
                                                 : "(not steady)";
        printf("%14.8g  %-27s", pv[k], sn);
        for (int i = 0; i < n; i++) {
          double a = re[(size_t)k * n + i], b = im[(size_t)k * n + i];
          if (b == 0.0) printf("  %.8g", a);
          else printf("  %.8g%+.8gi", a, b);
        }
        printf("\n");
      }
      if (!n_cross) printf("no eigenvalue crosses the imaginary axis between the values\n");
      for (int k = 0; k < n_cross; k++) {
        const mbd_lin_crossing *c = &cross[k];
        if (c->kind == MBD_LIN_CROSS_HOPF)
          printf("crossing: a complex pair (Hopf, weave-like; frequency %.10g rad/s) at %s = %.12g: its real "
                 "part turns %s from %s = %.8g to %.8g\n", c->freq, o.param, c->param,
                 c->to_unstable ? "positive" : "negative", o.param, pv[c->index - 1], pv[c->index]);
        else
          printf("crossing: a real eigenvalue (divergence, capsize-like) at %s = %.12g: it turns %s from %s = "
                 "%.8g to %.8g\n", o.param, c->param, c->to_unstable ? "positive" : "negative", o.param,
                 pv[c->index - 1], pv[c->index]);
      }
    }
    rc = 0;
  }
done:
  if (have_rec) cli_record_free(&rec);
  free(coords);
  free(rates);
  free(hold);
  free(pv);
  free(re);
  free(im);
  free(res);
  free(st);
  mbd_lin_free(L);
  mbd_model_free(m);
  return rc;
}
