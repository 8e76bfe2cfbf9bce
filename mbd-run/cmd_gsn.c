/* mbd-run/cmd_gsn.c — `mbd-run gsn`: how robust is the gait?  The Gait
 * Sensitivity Norm of the fixed point for floor steps (exact, from the
 * Jacobians: libmbd/gait/robust.h) and, with --survivable, the largest step
 * down and up the walker survives (bisection); with --param, both along a
 * parameter (on --threads, drawn by --plot).
 *
 * The parameter study runs in two phases (mbd_gait_robust_fixed, then
 * mbd_gait_robust_eval): the fixed points, followed serially by the secant
 * (cheap: rank 0 alone), then each value's GSN and bisections on their own.
 * Only the second phase is resumed and distributed, so the fixed points and
 * hence every number are the serial run's: SIGINT stops after the tasks
 * running (the bisections look between walks), and a CSV --out file gets
 * the values done (the rest "not-computed"; other outputs: nothing is
 * written), exit 130; --resume recomputes the fixed points, keeps the values
 * of a file of the same study (its record, record.h) and computes the
 * others.  Under mpirun (mpi.h) value i is computed on rank i % size and
 * the values are gathered to every rank; rank 0 prints and writes. */
#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "mbd-run/cli.h"
#include "mbd-run/plot.h"
#include "mbd-run/progress.h"
#include "mbd-run/record.h"

#include "mbd-run/mpi.h"

#define GSN_CMD "gsn"

/* the command's own options, taken out before the common parser */
typedef struct gsn_opts {
  const char *indicators;   /* "period,length,speed" */
  int survivable;
  double step_tol, return_tol, h0, hmax;
  int walk_steps;
  int threads;              /* --threads (0: all cores) */
  const char *plot;         /* --plot FILE (along a parameter) */
  int resume;               /* --resume (a study's CSV --out FILE) */
  const char *text[7];      /* as given, for the record */
} gsn_opts;

/* a positive finite number; 2 (bad usage) naming the option otherwise */
static int positive(const char *opt, const char *val, double *x)
{
  char *end;
  double v = strtod(val, &end);
  if (end == val || *end || !isfinite(v) || !(v > 0.0)) {
    cli_error(GSN_CMD ": %s %s: expected a positive number", opt, val);
    return 2;
  }
  *x = v;
  return 0;
}

static int take_own(int *argc, char **argv, gsn_opts *g)
{
  static const char *const names[] = {"--indicators", "--step-tol", "--return-tol", "--walk-steps", "--hmax",
                                      "--threads", "--plot"};
  int k = 0, n = *argc;
  for (int i = 0; i < n; i++) {
    const char *a = argv[i], *val = NULL;
    int which = -1;
    if (strcmp(a, "--survivable") == 0) {
      g->survivable = 1;
      continue;
    }
    if (strcmp(a, "--resume") == 0) {
      g->resume = 1;
      continue;
    }
    for (int j = 0; j < 7 && which < 0; j++) {
      size_t l = strlen(names[j]);
      if (strcmp(a, names[j]) == 0) {
        if (i + 1 >= n) {
          cli_error(GSN_CMD ": option '%s' needs a value", names[j]);
          return 2;
        }
        val = argv[++i];
        which = j;
      } else if (strncmp(a, names[j], l) == 0 && a[l] == '=') {
        val = a + l + 1;
        which = j;
      }
    }
    if (which < 0) {
      argv[k++] = argv[i];
      continue;
    }
    g->text[which] = val;
    switch (which) {
    case 0: g->indicators = val; break;
    case 1: if (positive("--step-tol", val, &g->step_tol)) return 2; break;
    case 2: if (positive("--return-tol", val, &g->return_tol)) return 2; break;
    case 3: {
      char *end;
      long s = strtol(val, &end, 10);
      if (end == val || *end || s < 1 || s > CLI_MAX_STEPS) {
        cli_error(GSN_CMD ": --walk-steps %s: expected an integer from 1 to %d", val, CLI_MAX_STEPS);
        return 2;
      }
      g->walk_steps = (int)s;
      break;
    }
    case 4: if (positive("--hmax", val, &g->hmax)) return 2; break;
    case 5: {
      char *end;
      long t = strtol(val, &end, 10);
      if (end == val || *end || t < 1 || t > 1024) {
        cli_error(GSN_CMD ": --threads %s: expected an integer in [1, 1024]", val);
        return 2;
      }
      g->threads = (int)t;
      break;
    }
    case 6: g->plot = val; break;
    }
  }
  *argc = k;
  return 0;
}

/* "period,length,speed" into ind; 2 for an unknown name (named) */
static int parse_indicators(const mbd_model *m, const char *text, mbd_indicator *ind, int *n)
{
  char buf[1024], *save = NULL;
  mbd_err err;
  *n = 0;
  if (strlen(text) >= sizeof buf) {
    cli_error(GSN_CMD ": --indicators: the list is too long");
    return 2;
  }
  strcpy(buf, text);
  for (char *t = strtok_r(buf, ",", &save); t; t = strtok_r(NULL, ",", &save)) {
    while (*t == ' ') t++;
    if (*n >= MBD_GSN_MAX_IND) {
      cli_error(GSN_CMD ": --indicators: at most %d", MBD_GSN_MAX_IND);
      return 2;
    }
    if (mbd_indicator_parse(m, t, &ind[*n], &err) != MBD_OK) {
      cli_error(GSN_CMD ": --indicators: %s", err.msg);
      return 2;
    }
    (*n)++;
  }
  if (*n == 0) {
    cli_error(GSN_CMD ": --indicators: no indicator given");
    return 2;
  }
  return 0;
}

static void fail(int json, const mbd_err *err)
{
  cli_error("%s", err->msg);
  if (json) cli_json_error(GSN_CMD, err->code, err->msg);
}

static void json_surv(FILE *f, const char *key, const mbd_survivable *s)
{
  fprintf(f, ", \"%s\": {\"survived\": ", key);
  json_num(f, s->h_ok);
  fprintf(f, ", \"fails\": ");
  if (isfinite(s->h_fail)) json_num(f, s->h_fail);
  else fprintf(f, "null");
  fprintf(f, ", \"steps_back\": %d, \"walks\": %d, \"failure\": ", s->k_back, s->walks);
  json_str(f, s->why);
  fprintf(f, "}");
}

/* the column names of a study's CSV */
static const char *study_header(const char *pname, int surv, char *buf, size_t size)
{
  snprintf(buf, size, "%s,ok,gsn,max_abs_eigenvalue%s", pname, surv ? ",step_down,step_up" : "");
  return buf;
}

static void write_sweep(FILE *f, const char *fmt, const char *pname, const mbd_robust_point *pts, int n, int nv,
                        int surv, const cli_record *rec, const char *oname, const mbd_model *m)
{
  if (strcmp(fmt, "csv") == 0) {
    char head[512];
    fprintf(f, "%s\n", study_header(pname, surv, head, sizeof head));
    cli_record_write(f, rec, oname);   /* after the column names (record.h) */
    for (int i = 0; i < n; i++) {
      if (!pts[i].done) {   /* interrupted: --resume computes it */
        fprintf(f, "%.17g,not-computed,,%s\n", pts[i].param, surv ? ",," : "");
        continue;
      }
      /* to the last bit (%.17g): what --resume reads back to write the same file */
      fprintf(f, "%.17g,%d,%.17g,%.17g", pts[i].param, pts[i].ok, pts[i].ok ? pts[i].gsn : NAN,
              pts[i].ok ? pts[i].max_abs : NAN);
      if (surv) fprintf(f, ",%.17g,%.17g", pts[i].ok ? pts[i].down.h_ok : NAN, pts[i].ok ? pts[i].up.h_ok : NAN);
      fprintf(f, "\n");
    }
  } else if (strcmp(fmt, "json") == 0) {
    fprintf(f, "{");
    cli_record_json(f, rec, oname, 0);
    fprintf(f, ", \"model\": ");
    json_str(f, m->name);
    fprintf(f, ", \"param\": ");
    json_str(f, pname);
    fprintf(f, ", \"sweep\": [");
    for (int i = 0; i < n; i++) {
      fprintf(f, "%s{\"param\": ", i ? ", " : "");
      json_num(f, pts[i].param);
      fprintf(f, ", \"ok\": %s", pts[i].ok ? "true" : "false");
      if (pts[i].fixed) {
        fprintf(f, ", \"fixed_point\": ");
        json_vec(f, pts[i].v, nv);
      }
      if (pts[i].ok) {
        fprintf(f, ", \"gsn\": ");
        json_num(f, pts[i].gsn);
        fprintf(f, ", \"max_abs_eigenvalue\": ");
        json_num(f, pts[i].max_abs);
        if (surv) {
          json_surv(f, "step_down", &pts[i].down);
          json_surv(f, "step_up", &pts[i].up);
        }
      } else {
        fprintf(f, ", \"error\": ");
        json_str(f, pts[i].why);
      }
      fprintf(f, "}");
    }
    fprintf(f, "]}\n");
  } else {
    fprintf(f, "Gait Sensitivity Norm of %s along %s\n%14s %14s %12s%s\n", m->name, pname, pname, "GSN",
            "max|lambda|", surv ? "   step down [m]    step up [m]" : "");
    for (int i = 0; i < n; i++) {
      if (!pts[i].ok) {
        fprintf(f, "%14.8g   %s: %s\n", pts[i].param, pts[i].fixed ? "no GSN" : "no gait", pts[i].why);
        continue;
      }
      fprintf(f, "%14.8g %14.8g %12.6f", pts[i].param, pts[i].gsn, pts[i].max_abs);
      if (surv) fprintf(f, " %15.6g %14.6g", pts[i].down.h_ok, pts[i].up.h_ok);
      fprintf(f, "\n");
    }
  }
}

/* --plot: the GSN against the parameter and, with the survivable steps,
 * below it the largest step down and up (their heights in mm); a value
 * without a gait breaks the lines. */
static int write_plot(const char *path, const mbd_model *m, const char *pname, const mbd_robust_point *pts,
                      int n, int surv)
{
  plot_format pf;
  char title[240];
  double w = 640, h1 = 340, h2 = surv ? 300 : 0;
  if (plot_format_from_path(path, &pf)) return 1;
  double *x = malloc(sizeof(double) * (size_t)n), *y = malloc(sizeof(double) * (size_t)n * 3);
  plot_doc *doc = x && y ? plot_doc_open(path, pf, w, h1 + h2) : NULL;
  if (!doc) {
    if (!x || !y) cli_error("out of memory");
    free(x);
    free(y);
    return 1;
  }
  for (int i = 0; i < n; i++) {
    x[i] = pts[i].param;
    y[i] = pts[i].ok ? pts[i].gsn : NAN;
    y[n + i] = pts[i].ok && surv ? -1e3 * pts[i].down.h_ok : NAN;   /* its depth, positive */
    y[2 * n + i] = pts[i].ok && surv ? 1e3 * pts[i].up.h_ok : NAN;
  }
  snprintf(title, sizeof title, "%s: Gait Sensitivity Norm along %s", m->name, pname);
  plot_doc_title(doc, title);
  plot_axes a;
  plot_style s = plot_style_color(0);
  s.marker = PLOT_MARK_CIRCLE;
  s.marker_size = 3;
  plot_axes_init(&a, doc, 0, 0, w, h1, title, pname, "GSN");
  plot_axes_extend(&a, x, 1, y, 1, n);
  plot_axes_begin(&a);
  plot_line(&a, x, 1, y, 1, n, s, NULL);
  plot_axes_end(&a);
  if (surv) {
    plot_axes_init(&a, doc, 0, h1, w, h2, "largest survivable floor step", pname, "step height [mm]");
    plot_axes_extend(&a, x, 1, y + n, 1, n);
    plot_axes_extend(&a, x, 1, y + 2 * n, 1, n);
    plot_axes_extend_xy(&a, x[0], 0.0);
    plot_axes_begin(&a);
    s = plot_style_color(1);
    s.marker = PLOT_MARK_SQUARE;
    s.marker_size = 3;
    plot_line(&a, x, 1, y + n, 1, n, s, "step down");
    s = plot_style_color(2);
    s.marker = PLOT_MARK_CIRCLE;
    s.marker_size = 3;
    plot_line(&a, x, 1, y + 2 * n, 1, n, s, "step up");
    plot_axes_end(&a);
  }
  free(x);
  free(y);
  return plot_doc_close(doc, 1);
}

/* ---- the parameter study: --resume, SIGINT, MPI ---- */

/* a number of a resumed row: finite (nan: a value written without a GSN) */
static int row_num(const char *s, int want_nan, double *x)
{
  char *end;
  errno = 0;
  *x = strtod(s, &end);
  if (end == s || *end || errno == ERANGE) return -1;
  return want_nan ? (isnan(*x) ? 0 : -1) : (isfinite(*x) ? 0 : -1);
}

/* the file's record (checked first: it names what differs), then its column names */
static int check_head(const char *path, const char *pname, const char *head, const cli_resume_csv *rd,
                      const cli_record *rec)
{
  char shown[200];
  if (cli_record_check(&rd->rec, rd->have_rec, rec, path)) return -1;
  if (strcmp(rd->head, head) != 0) {
    cli_text_quote(rd->head, shown, sizeof shown);
    cli_error(GSN_CMD ": --resume: %s:%ld: not a study along %s: the header is '%s', expected '%s'", path,
              rd->head_line, pname, shown, head);
    return -1;
  }
  return 0;
}

/* Read a study's CSV (written by this command for the same study: its
 * record equal to rec) into pts, whose fixed points are this run's: the
 * values done there become done here.  1 if the file does not exist, -1
 * after a message (the file is left alone), else 0 with *kept values. */
static int read_study(const char *path, const char *pname, int surv, int n, mbd_robust_point *pts,
                      const cli_record *rec, int *kept)
{
  FILE *f = fopen(path, "r");
  char line[4096], head[512], want[64], shown[200];
  cli_resume_csv rd;
  int checked = 0, i = 0, nfield = surv ? 6 : 4;
  *kept = 0;
  if (!f) {
    if (errno == ENOENT) return 1;
    cli_error(GSN_CMD ": --resume: %s: %s", path, strerror(errno));
    return -1;
  }
  study_header(pname, surv, head, sizeof head);
  cli_resume_init(&rd, f, GSN_CMD, path);
  for (;;) {
    int got = cli_resume_row(&rd, line, sizeof line);
    if (got < 0) goto bad;
    if (got == 0) break;
    if (!checked) {
      if (check_head(path, pname, head, &rd, rec)) goto bad;
      checked = 1;
    }
    char *fld[8];
    int nf = cli_csv_split(line, fld, 8);
    if (nf != nfield) {
      cli_error(GSN_CMD ": --resume: %s:%ld: expected %d fields%s", path, rd.lineno, nfield,
                nf < 0 ? " (bad quoting)" : "");
      goto bad;
    }
    if (i >= n) {
      cli_error(GSN_CMD ": --resume: %s:%ld: more values than --points %d", path, rd.lineno, n);
      goto bad;
    }
    mbd_robust_point *p = &pts[i];
    snprintf(want, sizeof want, "%.17g", p->param);
    if (strcmp(fld[0], want) != 0) {
      cli_text_quote(fld[0], shown, sizeof shown);
      cli_error(GSN_CMD ": --resume: %s:%ld: %s = %s is not value %d of the study (%s)", path, rd.lineno, pname,
                shown, i, want);
      goto bad;
    }
    i++;
    if (strcmp(fld[1], "not-computed") == 0) {
      for (int k = 2; k < nfield; k++)
        if (fld[k][0]) goto badrow;
      continue;
    }
    int ok = strcmp(fld[1], "1") == 0;
    if (!ok && strcmp(fld[1], "0") != 0) goto badrow;
    double x[4];
    for (int k = 2; k < nfield; k++)
      if (row_num(fld[k], !ok, &x[k - 2])) goto badrow;
    if (ok && !p->fixed) {
      cli_error(GSN_CMD ": --resume: %s:%ld: %s = %s has a GSN in the file, but no fixed point in this run: "
                "not the same study", path, rd.lineno, pname, fld[0]);
      goto bad;
    }
    if (!p->fixed) {   /* no gait here either: nothing to keep */
      (*kept)++;
      continue;
    }
    p->done = 1;
    p->ok = ok;
    if (ok) {
      p->gsn = x[0];
      p->max_abs = x[1];
      if (surv) {
        p->down.h_ok = x[2];
        p->up.h_ok = x[3];
      }
    } else snprintf(p->why, sizeof p->why, "no GSN (kept from %s)", path);
    (*kept)++;
    continue;
  badrow:
    cli_error(GSN_CMD ": --resume: %s:%ld: a malformed value", path, rd.lineno);
    goto bad;
  }
  if (ferror(f) || !rd.have_head) {
    cli_error(GSN_CMD ": --resume: %s: %s", path, ferror(f) ? "read error" : rd.lineno == 0 ? "empty file" : "no header");
    goto bad;
  }
  if (!checked && check_head(path, pname, head, &rd, rec)) goto bad;
  fclose(f);
  cli_record_free(&rd.rec);
  return 0;
bad:
  fclose(f);
  cli_record_free(&rd.rec);
  return -1;
}

int cmd_gsn(int argc, char **argv)
{
  cli_opts o;
  gsn_opts go = {"period,length,speed", 0, 1e-5, 1e-6, 1e-3, 0.5, 100, 0, NULL, 0, {0}};
  int load_rc, rc = 1, nv, n_ind, json, csv, start, rank = 0, size = 1, sync_pending = 0, agreed = 0;
  mbd_model *m = NULL;
  mbd_gait *g = NULL;
  mbd_err err;
  mbd_fp_result fp;
  mbd_gsn_result res;
  mbd_indicator ind[MBD_GSN_MAX_IND];
  mbd_survivable sd = {0}, su = {0};
  double v[MBD_GAIT_MAX_NV], *resp = NULL;
  mbd_robust_point *pts = NULL;
  cli_record rec;
  cli_file cf = {0};
  char nb[160];
  cli_record_init(&rec, GSN_CMD);
  if (take_own(&argc, argv, &go)) return 2;
  if (cli_parse(argc, argv, GSN_CMD,
                "set method dt tol format guess jacobian max-iter fp-tol steps out param from to points", &o) ||
      cli_format_ok(&o, GSN_CMD, "text json csv"))
    return 2;
  if (o.param && (!o.have_from || !o.have_to)) {
    cli_error(GSN_CMD ": --param needs --from and --to");
    return 2;
  }
  if (!o.param && (o.have_from || o.have_to || o.points)) {
    cli_error(GSN_CMD ": --from, --to and --points need --param");
    return 2;
  }
  if (o.param && o.points == 0) o.points = 11;
  if (o.param && o.from == o.to && o.points > 1) {
    cli_error(GSN_CMD ": --from and --to are the same value (%g): an empty range for %d points", o.from,
              o.points);
    return 2;
  }
  if (!o.param && (go.threads || go.plot || go.resume)) {
    cli_error(GSN_CMD ": %s is for a parameter study (--param NAME --from A --to B)",
              go.plot ? "--plot" : go.threads ? "--threads" : "--resume");
    return 2;
  }
  if (go.resume && (!o.out || strcmp(o.format, "csv") != 0)) {
    cli_error(GSN_CMD ": --resume continues a parameter study written with --format csv --out FILE");
    return 2;
  }
  if (go.plot) {
    plot_format pf;
    if (plot_format_from_path(go.plot, &pf)) {
      cli_error(GSN_CMD ": --plot %s: the file name must end in .svg, .png or .pdf", go.plot);
      return 2;
    }
  }
  json = strcmp(o.format, "json") == 0;
  csv = strcmp(o.format, "csv") == 0;
  if (go.hmax < go.h0) go.h0 = go.hmax;
  /* under mpirun every rank runs this; a failure before the agreement point
   * of the study makes every rank stop there (see done:) */
  if (mbdmpi_start() < 0) return 1;
  rank = mbdmpi_rank();
  size = mbdmpi_size();
  sync_pending = 1;
  if (rank > 0 && !freopen("/dev/null", "w", stdout)) goto done;   /* rank 0 prints */
  if (size > 1 && !o.param) {
    cli_error(GSN_CMD ": only a parameter study (--param) is distributed over MPI ranks; run a single gsn "
                      "without mpirun");
    rc = 2;
    goto done;
  }
  cli_catch_sigint(rank == 0);   /* SIGINT is rank 0's */
  if (!(m = cli_load_as(&o, json ? GSN_CMD : NULL, &load_rc))) {
    rc = load_rc;
    goto done;
  }
  if ((rc = parse_indicators(m, go.indicators, ind, &n_ind))) goto done;
  rc = 1;
  if (cli_record_opts(&rec, GSN_CMD, m, &o, 1)) goto done;
  cli_record_add(&rec, "indicators", "%s", go.indicators);
  if (go.survivable) {
    char b[32];
    cli_record_add(&rec, "survivable.step_tol", "%s", cli_record_g(go.step_tol, b));
    cli_record_add(&rec, "survivable.return_tol", "%s", cli_record_g(go.return_tol, b));
    cli_record_add(&rec, "survivable.walk_steps", "%d", go.walk_steps);
    cli_record_add(&rec, "survivable.hmax", "%s", cli_record_g(go.hmax, b));
  }
  if (rank == 0 && ((o.out && cli_file_check(o.out)) || (go.plot && cli_file_check(go.plot)))) goto done;
  if (!(g = mbd_gait_alloc(m, &o.gait, &err))) {
    fail(json, &err);
    goto done;
  }
  nv = mbd_gait_nv(g);
  if ((start = cli_start_point(&o, m, g, 1, "--guess", v, &err)) != 0) {
    if (start == 2) rc = 2;
    else fail(json, &err);
    goto done;
  }
  if (o.param) {
    int ip = mbd_model_find_p(m, o.param);
    if (ip < 0) {
      cli_error(GSN_CMD ": %s has no (free) parameter named '%s'", m->file, o.param);
      rc = 2;
      goto done;
    }
    char b[32];
    cli_record_add(&rec, "sweep.param", "%s", o.param);
    cli_record_add(&rec, "sweep.from", "%s", cli_record_g(o.from, b));
    cli_record_add(&rec, "sweep.to", "%s", cli_record_g(o.to, b));
    cli_record_add(&rec, "sweep.points", "%d", o.points);
    /* notes: they decide no number */
    if (go.threads > 0) cli_record_add(&rec, "threads", "%d", go.threads);
    else cli_record_add(&rec, "threads", "auto");
    if (size > 1) cli_record_add(&rec, "mpi_ranks", "%d", size);
    if (!(pts = calloc((size_t)o.points, sizeof *pts))) {
      cli_error("out of memory");
      goto done;
    }
    /* the fixed points, serially, on rank 0; then the values the file has */
    if (rank == 0 && mbd_gait_robust_fixed(g, ip, o.from, o.to, o.points, v, pts, &err) != MBD_OK) {
      fail(json, &err);
      goto done;
    }
    if (rank == 0 && go.resume) {
      int kept, r = read_study(o.out, o.param, go.survivable, o.points, pts, &rec, &kept);
      if (r < 0) goto done;
      if (r == 1) fprintf(stderr, "mbd-run: gsn: --resume: %s does not exist yet: computing every value\n", o.out);
      else fprintf(stderr, "mbd-run: gsn: resuming %s: %d of %d values kept\n", o.out, kept, o.points);
    }
    /* the agreement point: every rank set up; rank 0's values everywhere */
    sync_pending = 0;
    if (!mbdmpi_all_ok(1)) goto done;
    agreed = 1;   /* from here every rank reaches done: at the same collective call */
    if (mbdmpi_bcast_bytes(pts, (size_t)o.points * sizeof *pts)) {
      cli_error(GSN_CMD ": MPI broadcast failed");
      goto done;
    }
    cli_rank_bar bar = {{0}, rank == 0 && isatty(2), 0.0, size};
    mbd_robust_opts ro = {.n_ind = n_ind, .ind = ind, .gsn_steps = o.steps > 0 ? o.steps : 0,
                          .survivable = go.survivable, .walk_steps = go.walk_steps, .ret_tol = go.return_tol,
                          .tol = go.step_tol, .h0 = go.h0, .hmax = go.hmax, .threads = go.threads,
                          .part = rank, .parts = size, .cancel = &cli_interrupted,
                          .progress = cli_rank_bar_show, .ctx = &bar};
    if (bar.on) {
      long tasks = 0;
      for (int i = 0; i < o.points; i++) tasks += !pts[i].done;
      cli_progress_init(&bar.p, GSN_CMD, (double)tasks * (go.survivable ? 2 : 1));
    }
    int erc = mbd_gait_robust_eval(g, &ro, ip, o.points, pts, &err);
    if (bar.on) cli_progress_done(&bar.p);
    if (erc != MBD_OK) fail(json, &err);
    if (size > 1) {   /* every rank's values to every rank (a failed rank: every rank fails) */
      if (rank == 0 && cli_interrupted) mbdmpi_cancel_send();   /* if no task of rank 0's finished since */
      mbd_mfpt_share share = mbdmpi_mfpt_share;   /* unit i on rank i % size, as the values were dealt */
      if (!share || share(NULL, erc == MBD_OK ? pts : NULL, sizeof *pts, o.points, 1)) {
        if (erc == MBD_OK) cli_error(GSN_CMD ": the MPI exchange of the values failed");
        goto done;
      }
    } else if (erc != MBD_OK) goto done;
    int any = 0, ndone = 0;
    for (int i = 0; i < o.points; i++) {
      any |= pts[i].ok;
      ndone += pts[i].done;
    }
    if (rank != 0) {   /* rank 0 writes */
      rc = 0;
      goto done;
    }
    char oname[256] = "-";
    FILE *f = stdout;
    if (ndone < o.points) {   /* interrupted: a CSV file gets the values done, nothing else is written */
      if (csv && o.out) {
        if (cli_file_open(&cf, o.out)) goto done;
        cli_record_output(o.out, oname, sizeof oname);
        write_sweep(cf.f, o.format, o.param, pts, o.points, nv, go.survivable, &rec, oname, m);
        if (cli_file_commit(&cf)) goto done;
        cli_error(GSN_CMD ": interrupted: %d of %d values computed, written to %s; rerun with --resume to finish",
                  ndone, o.points, o.out);
      } else
        cli_error(GSN_CMD ": interrupted: nothing written (a study written with --format csv --out FILE can be "
                          "resumed)");
      rc = 130;
      goto done;
    }
    if (o.out) {
      if (cli_file_open(&cf, o.out)) goto done;
      f = cf.f;
      cli_record_output(o.out, oname, sizeof oname);
    }
    if (go.plot && write_plot(go.plot, m, o.param, pts, o.points, go.survivable)) goto done;
    write_sweep(f, o.format, o.param, pts, o.points, nv, go.survivable, &rec, oname, m);
    if (o.out && cli_file_commit(&cf)) goto done;
    if (o.out && !json && !csv) printf("written to %s\n", o.out);
    if (go.plot && ((!json && !csv) || o.out)) printf("plot written to %s\n", go.plot);
    if (!any) {
      cli_error(GSN_CMD ": no value of the parameter has a gait with a GSN");
      goto done;
    }
    rc = 0;
    goto done;
  }
  if (mbd_gait_fixedpoint(g, v, &fp, NULL, NULL, &err) != MBD_OK) {
    mbd_err_prefix(&err, GSN_CMD ": ");
    fail(json, &err);
    goto done;
  }
  if (mbd_gait_gsn(g, v, n_ind, ind, o.steps > 0 ? o.steps : 0, &res, &err) != MBD_OK) {
    fail(json, &err);
    goto done;
  }
  if (!(resp = malloc((size_t)res.steps * (size_t)n_ind * sizeof(double)))) {
    mbd_err_set(&err, MBD_ENOMEM, "out of memory");
    fail(json, &err);
    goto done;
  }
  mbd_gsn_response(&res, nv, n_ind, res.steps, resp);
  if (go.survivable &&
      (mbd_gait_survivable(g, v, -1, go.walk_steps, go.return_tol, go.step_tol, go.h0, go.hmax, &sd, &err) !=
           MBD_OK ||
       mbd_gait_survivable(g, v, +1, go.walk_steps, go.return_tol, go.step_tol, go.h0, go.hmax, &su, &err) !=
           MBD_OK)) {
    fail(json, &err);
    goto done;
  }
  if (cli_interrupted) {   /* between the phases of one value: nothing to keep */
    cli_error(GSN_CMD ": interrupted: nothing written");
    rc = 130;
    goto done;
  }
  FILE *f = stdout;
  char oname[256] = "-";
  if (o.out) {
    if (cli_file_open(&cf, o.out)) goto done;
    f = cf.f;
    cli_record_output(o.out, oname, sizeof oname);
  }
  if (csv) {
    /* the response to the unit floor step, one row per step */
    fprintf(f, "step");
    for (int i = 0; i < n_ind; i++) {
      fprintf(f, ",");
      cli_csv_field(f, mbd_indicator_name(m, &ind[i], nb, sizeof nb));
    }
    fprintf(f, ",gsn_partial\n");
    cli_record_write(f, &rec, oname);   /* after the column names (record.h) */
    double s = 0.0;
    for (int k = 0; k < res.steps; k++) {
      fprintf(f, "%d", k);
      for (int i = 0; i < n_ind; i++) {
        double e = resp[(size_t)k * n_ind + i];
        s += e * e;
        fprintf(f, ",%.17g", e);
      }
      fprintf(f, ",%.17g\n", sqrt(s));
    }
  } else if (json) {
    fprintf(f, "{");
    cli_record_json(f, &rec, oname, 0);
    fprintf(f, ", \"model\": ");
    json_str(f, m->name);
    fprintf(f, ", ");
    json_independent(f, m);
    fprintf(f, ", \"fixed_point\": ");
    json_vec(f, v, nv);
    fprintf(f, ", \"max_abs_eigenvalue\": ");
    json_num(f, res.max_abs);
    fprintf(f, ", \"indicators\": [");
    for (int i = 0; i < n_ind; i++) {
      fprintf(f, "%s", i ? ", " : "");
      json_str(f, mbd_indicator_name(m, &ind[i], nb, sizeof nb));
    }
    fprintf(f, "], \"gsn\": ");
    json_num(f, res.gsn);
    fprintf(f, ", \"gsn_parts\": ");
    json_vec(f, res.part, n_ind);
    fprintf(f, ", \"steps\": %d, \"tail\": ", res.steps);
    json_num(f, res.tail);
    fprintf(f, ", \"indicators_at_fixed_point\": ");
    json_vec(f, res.e0, n_ind);
    fprintf(f, ", \"dS_dh\": ");
    json_vec(f, res.B, nv);
    fprintf(f, ", \"dS_dhp\": ");
    json_vec(f, res.Bp, nv);
    fprintf(f, ", \"de_dh\": ");
    json_vec(f, res.D, n_ind);
    fprintf(f, ", \"de_dhp\": ");
    json_vec(f, res.Dp, n_ind);
    fprintf(f, ", \"response\": [");
    for (int k = 0; k < res.steps && k < 1000; k++) {
      fprintf(f, "%s", k ? ", " : "");
      json_vec(f, resp + (size_t)k * n_ind, n_ind);
    }
    fprintf(f, "]");
    if (go.survivable) {
      json_surv(f, "step_down", &sd);
      json_surv(f, "step_up", &su);
    }
    fprintf(f, "}\n");
  } else {
    fprintf(f, "Gait Sensitivity Norm of %s for a floor step (exact, %s)\n", m->name,
            mbd_integ_name(o.gait.sim.method));
    fprintf(f, "fixed point:");
    for (int i = 0; i < nv; i++)
      fprintf(f, "  %s = %.10g", mbd_model_state_name(m, m->section.indep[i], nb, sizeof nb), v[i]);
    fprintf(f, "\nmax |lambda| = %.6f\n", res.max_abs);
    fprintf(f, "indicator        at v*          de/dh        de/dhp   sqrt(sum e_k^2)\n");
    for (int i = 0; i < n_ind; i++)
      fprintf(f, "  %-10s %12.6g %14.6g %13.6g %14.6g\n", mbd_indicator_name(m, &ind[i], nb, sizeof nb),
              res.e0[i], res.D[i], res.Dp[i], res.part[i]);
    fprintf(f, "GSN = %.10g (over %d steps; |dv| left %.2g)\n", res.gsn, res.steps, res.tail);
    if (go.survivable) {
      fprintf(f, "largest survivable step (back within %g of the cycle in %d steps, bisection to %g m):\n",
              go.return_tol, go.walk_steps, go.step_tol);
      const mbd_survivable *s[2] = {&sd, &su};
      for (int j = 0; j < 2; j++) {
        if (isfinite(s[j]->h_fail))
          fprintf(f, "  %s %.6g m survived (back in %d steps); %.6g m not: %s\n", j ? "up:  " : "down:",
                  s[j]->h_ok, s[j]->k_back, s[j]->h_fail, s[j]->why);
        else
          fprintf(f, "  %s every step to %.6g m survived (--hmax)\n", j ? "up:  " : "down:", s[j]->h_ok);
      }
    }
  }
  if (o.out) {
    if (cli_file_commit(&cf)) goto done;
    if (!json && !csv) printf("written to %s\n", o.out);
  }
  rc = 0;
done:
  if (sync_pending) (void)mbdmpi_all_ok(0);   /* failed before the agreement: release the others */
  if (agreed && size > 1) mbdmpi_cancel_drain();
  mbdmpi_stop();
  if (cf.f) cli_file_abort(&cf);
  free(pts);
  free(resp);
  cli_record_free(&rec);
  mbd_gait_free(g);
  mbd_model_free(m);
  return rc;
}
