/* mbd-run/cmd_sweep.c — `mbd-run sweep`: the fixed point followed along a
 * parameter, its eigenvalues and stability per point, and the bifurcations
 * (fold, flip, Neimark–Sacker) located between points. */
#define _GNU_SOURCE   /* fmemopen */
#include <errno.h>
#include <math.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "mbd-run/cli.h"
#include "mbd-run/plot.h"
#include "mbd-run/record.h"

#include "mbd-run/mpi.h"

#define MAX_BIFS 32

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

static const char *branch_name(int b)
{
  return b == 2 ? "period-2" : "period-1";
}

/* The section variable the diagram shows: the first that changes along the
 * points solved (a spatial walker's lateral variables may stay 0 on its
 * whole branch), else the first. */
static int diagram_variable(int nv, const mbd_sweep_point *pts, int n)
{
  for (int k = 0; k < nv; k++) {
    double lo = INFINITY, hi = -INFINITY;
    for (int i = 0; i < n; i++)
      if (pts[i].ok) lo = fmin(lo, pts[i].v[k]), hi = fmax(hi, pts[i].v[k]);
    if (hi - lo > 1e-12 * (1.0 + fmax(fabs(lo), fabs(hi)))) return k;
  }
  return 0;
}

/* The bifurcation diagram: the first section variable that changes (above)
 * against the parameter, stable solid, unstable dashed, bifurcations
 * marked. */
static int write_plot(const char *path, const mbd_model *m, const char *pname, const mbd_sweep_point *pts, int n,
                      const mbd_bifurcation *bifs, int nb, mbd_gait *g, int ip)
{
  plot_format pf;
  char yl[160], title[240];
  if (plot_format_from_path(path, &pf)) return 1;
  plot_doc *doc = plot_doc_open(path, pf, 640, 420);
  if (!doc) return 1;
  int iv = diagram_variable(mbd_gait_nv(g), pts, n);
  mbd_model_state_name(m, m->section.indep[iv], yl, sizeof yl);
  snprintf(title, sizeof title, "%s: bifurcation diagram in %s", m->name, pname);
  plot_doc_title(doc, title);
  plot_axes a;
  plot_axes_init(&a, doc, 0, 0, 640, 420, title, pname, yl);
  double *x = malloc(sizeof(double) * (size_t)(n + 1)), *y = malloc(sizeof(double) * (size_t)(n + 1));
  double *y2 = malloc(sizeof(double) * (size_t)(n + 1));
  if (!x || !y || !y2) {
    free(x);
    free(y);
    free(y2);
    plot_doc_close(doc, 0);
    return 1;
  }
  /* the period-2 orbit's other point, S(v), drawn as the second arm */
  double saved = mbd_gait_data(g)->p[ip];
  for (int i = 0; i < n; i++) {
    double sv[MBD_GAIT_MAX_NV];
    mbd_step_info info;
    mbd_err e;
    y2[i] = NAN;
    if (!pts[i].ok || pts[i].branch != 2) continue;
    mbd_gait_data(g)->p[ip] = pts[i].param;
    if (mbd_gait_map(g, pts[i].v, sv, &info, &e) == MBD_OK && info.outcome == MBD_OUT_COMPLETED) y2[i] = sv[iv];
  }
  mbd_gait_data(g)->p[ip] = saved;
  for (int i = 0; i < n; i++)
    if (pts[i].ok) {
      plot_axes_extend_xy(&a, pts[i].param, pts[i].v[iv]);
      if (isfinite(y2[i])) plot_axes_extend_xy(&a, pts[i].param, y2[i]);
    }
  for (int k = 0; k < nb; k++) plot_axes_extend_xy(&a, bifs[k].param, bifs[k].v[iv]);   /* a fold lies beyond the points */
  plot_axes_begin(&a);
  int legend[2][2] = {{0, 0}, {0, 0}};
  /* runs of equal (branch, stability) */
  for (int i = 0; i < n;) {
    if (!pts[i].ok) {
      i++;
      continue;
    }
    int b = pts[i].branch == 2, st = pts[i].stable, k = 0, j = i, i0 = i;
    while (j < n && pts[j].ok && (pts[j].branch == 2) == b && pts[j].stable == st) {
      x[k] = pts[j].param;
      y[k++] = pts[j].v[iv];
      j++;
    }
    /* join to the next point of the same branch */
    if (j < n && pts[j].ok && (pts[j].branch == 2) == b) {
      x[k] = pts[j].param;
      y[k++] = pts[j].v[iv];
    }
    plot_style s = st ? plot_style_color(b) : plot_style_dashed(b);
    if (b) plot_line(&a, x, 1, y2 + i0, 1, k, s, NULL);
    char lab[64];
    snprintf(lab, sizeof lab, "%s %s", branch_name(b ? 2 : 1), st ? "stable" : "unstable");
    plot_line(&a, x, 1, y, 1, k, s, legend[b][st] ? NULL : lab);
    legend[b][st] = 1;
    i = j;
  }
  for (int k = 0; k < nb; k++) {
    plot_style s = plot_style_color(2 + (int)bifs[k].kind);
    s.width = 0;
    s.marker = bifs[k].kind == MBD_BIF_FOLD ? PLOT_MARK_SQUARE : bifs[k].kind == MBD_BIF_FLIP ? PLOT_MARK_CIRCLE
                                                                                              : PLOT_MARK_CROSS;
    s.marker_size = 5;
    int first = 1;
    for (int j = 0; j < k; j++) first &= bifs[j].kind != bifs[k].kind;
    plot_line(&a, &bifs[k].param, 1, &bifs[k].v[iv], 1, 1, s, first ? mbd_bif_name(bifs[k].kind) : NULL);
  }
  plot_axes_end(&a);
  free(x);
  free(y);
  free(y2);
  return plot_doc_close(doc, 1);
}

static void write_csv(FILE *f, const mbd_model *m, const char *pname, int nv, const mbd_sweep_point *pts, int n,
                      const cli_record *rec, const char *output)
{
  char nb[160];
  cli_csv_field(f, pname);   /* names quoted when they hold a comma or a quote */
  fprintf(f, ",ok");
  for (int i = 0; i < nv; i++) {
    fputc(',', f);
    cli_csv_field(f, mbd_model_state_name(m, m->section.indep[i], nb, sizeof nb));
  }
  for (int i = 0; i < nv; i++) fprintf(f, ",re%d,im%d", i + 1, i + 1);
  fprintf(f, ",max_abs,stable,iterations,step_period,step_length,speed,branch\n");
  if (rec) cli_record_write(f, rec, output);   /* after the column names (record.h) */
  for (int k = 0; k < n; k++) {
    const mbd_sweep_point *p = &pts[k];
    fprintf(f, "%.12g,%d", p->param, p->ok);
    /* the fixed point, the eigenvalues, the period and the length to the
     * last bit (%.17g): what --resume reads back to continue exactly where
     * the run stopped and to write the same file */
    for (int i = 0; i < nv; i++) {
      if (p->ok) fprintf(f, ",%.17g", p->v[i]);
      else fprintf(f, ",");
    }
    for (int i = 0; i < nv; i++) {
      if (p->ok) fprintf(f, ",%.17g,%.17g", p->re[i], p->im[i]);
      else fprintf(f, ",,");
    }
    if (p->ok)
      fprintf(f, ",%.10g,%d,%d,%.17g,%.17g,%.10g,%s\n", p->max_abs, p->stable, p->iterations, p->period,
              p->length, p->period > 0 ? p->length / p->period : 0.0, branch_name(p->branch));
    else
      fprintf(f, ",,,,,,,%s\n", branch_name(p->branch));
  }
}

/* ---- SIGINT and --resume (natural continuation) ---- */

static double grid_value(const cli_opts *o, int i)
{
  return o->points == 1 ? o->from : o->from + (o->to - o->from) * i / (o->points - 1);
}

static int num(const char *s, double *x)
{
  char *end;
  errno = 0;
  *x = strtod(s, &end);
  return end == s || *end || errno == ERANGE || !isfinite(*x);
}

/* the run's record (record.h): everything that decides the points */
static int make_record(cli_record *r, const mbd_model *m, const char *path, const cli_opts *o, int block,
                       int arclength, double ds, const double *v0, int nv, int threads, int ranks)
{
  char g[32];
  cli_record_init(r, "sweep");
  if (cli_record_model(r, m, path)) return -1;
  cli_record_add(r, "param", "%s", o->param);
  cli_record_add(r, "from", "%s", cli_record_g(o->from, g));
  cli_record_add(r, "to", "%s", cli_record_g(o->to, g));
  cli_record_add(r, "points", "%d", o->points);
  if (arclength) {
    cli_record_add(r, "continuation", "arclength");
    cli_record_add(r, "ds", "%s", cli_record_g(ds, g));
  } else {
    cli_record_add(r, "continuation", "natural");
    cli_record_add(r, "block", "%d", block > 0 ? block : MBD_SWEEP_PAIR);
  }
  cli_record_vec(r, "start", v0, nv);   /* --guess or the model's initial state */
  cli_record_sim(r, "sim", &o->gait.sim);
  cli_record_add(r, "map_steps", "%d", o->gait.map_steps);
  cli_record_add(r, "jacobian", "%s", mbd_jac_name(o->gait.jac));
  cli_record_add(r, "fd_step", "%s", cli_record_g(o->gait.fd_step, g));
  cli_record_add(r, "max_iter", "%d", o->gait.max_iter);
  cli_record_add(r, "newton_tol", "%s", cli_record_g(o->gait.tol, g));
  /* notes: no number depends on them */
  if (threads > 0) cli_record_add(r, "threads", "%d", threads);
  else cli_record_add(r, "threads", "auto");
  cli_record_add(r, "mpi_ranks", "%d", ranks);
  if (r->oom) {
    cli_error("out of memory");
    return -1;
  }
  return 0;
}

/* the file's record (checked first: it names what differs), then its column names */
static int check_head(const char *path, const mbd_model *m, const cli_opts *o, const char *want, const char *head,
                      long head_line, const cli_record *frec, int have_rec, const cli_record *rec)
{
  char shown[200];
  if (cli_record_check(frec, have_rec, rec, path)) return -1;
  if (strcmp(head, want) != 0) {
    cli_text_quote(head, shown, sizeof shown);
    cli_error("sweep: --resume: %s:%ld: not a sweep of %s in '%s': the header is '%s'", path, head_line, m->name,
              o->param, shown);
    return -1;
  }
  return 0;
}

/* Read the period-one rows of a sweep CSV written by this command for the
 * same run (its record equal to rec): 1 if the file does not exist, -1 on a
 * mismatch (the file is left alone), else 0 with *kept rows in pts. */
static int read_csv(const char *path, const mbd_model *m, const cli_opts *o, const cli_record *rec, int nv,
                    mbd_sweep_point *pts, int *kept)
{
  FILE *f = fopen(path, "r");
  char line[8192], head[8192], want[64], shown[200];
  cli_resume_csv rd;
  int checked = 0;
  *kept = 0;
  if (!f) {
    if (errno == ENOENT) return 1;
    cli_error("sweep: --resume: %s: %s", path, strerror(errno));
    return -1;
  }
  /* the header this run would write */
  FILE *hf = fmemopen(head, sizeof head, "w");
  if (!hf) {
    fclose(f);
    cli_error("sweep: --resume: out of memory");
    return -1;
  }
  write_csv(hf, m, o->param, nv, pts, 0, NULL, NULL);
  fclose(hf);
  head[strcspn(head, "\n")] = '\0';
  int nfield = 2 + 3 * nv + 7;
  cli_resume_init(&rd, f, "sweep", path);
  for (;;) {
    int got = cli_resume_row(&rd, line, sizeof line);
    if (got < 0) goto bad;
    if (got == 0) break;
    if (!checked) {
      if (check_head(path, m, o, head, rd.head, rd.head_line, &rd.rec, rd.have_rec, rec)) goto bad;
      checked = 1;
    }
    char *fld[64];
    int nf = cli_csv_split(line, fld, 64);
    if (nf != nfield) {
      cli_error("sweep: --resume: %s:%ld: expected %d fields%s", path, rd.lineno, nfield, nf < 0 ? " (bad quoting)" : "");
      goto bad;
    }
    if (strcmp(fld[nfield - 1], "period-1") != 0) break;   /* the period-2 branch follows */
    int i = *kept;
    if (i >= o->points) {
      cli_error("sweep: --resume: %s:%ld: more points than --points %d", path, rd.lineno, o->points);
      goto bad;
    }
    snprintf(want, sizeof want, "%.12g", grid_value(o, i));
    if (strcmp(fld[0], want) != 0) {
      cli_error("sweep: --resume: %s:%ld: %s = %s is not point %d of --from %g --to %g --points %d "
                "(expected %s): not the same sweep", path, rd.lineno, o->param, fld[0], i, o->from, o->to,
                o->points, want);
      goto bad;
    }
    mbd_sweep_point *p = &pts[i];
    memset(p, 0, sizeof *p);
    p->param = grid_value(o, i);
    p->branch = 1;
    p->ok = strcmp(fld[1], "1") == 0;
    if (!p->ok && strcmp(fld[1], "0") != 0) goto badrow;
    if (p->ok) {
      double x;
      for (int k = 0; k < nv; k++)
        if (num(fld[2 + k], &p->v[k])) goto badrow;
      for (int k = 0; k < nv; k++)
        if (num(fld[2 + nv + 2 * k], &p->re[k]) || num(fld[3 + nv + 2 * k], &p->im[k])) goto badrow;
      int b = 2 + 3 * nv;
      if (num(fld[b], &p->max_abs) || num(fld[b + 1], &x) || (x != 0.0 && x != 1.0)) goto badrow;
      p->stable = x != 0.0;
      /* an iteration count: an integer Newton could have made (no float-to-int overflow) */
      if (num(fld[b + 2], &x) || x != floor(x) || x < 0 || x > 1000000) {
        cli_text_quote(fld[b + 2], shown, sizeof shown);
        cli_error("sweep: --resume: %s:%ld: iterations '%s' is not an integer in [0, 1000000]", path, rd.lineno,
                  shown);
        goto bad;
      }
      p->iterations = (int)x;
      if (num(fld[b + 3], &p->period) || num(fld[b + 4], &p->length)) goto badrow;
    }
    (*kept)++;
    continue;
  badrow:
    cli_error("sweep: --resume: %s:%ld: a malformed value", path, rd.lineno);
    goto bad;
  }
  if (ferror(f) || !rd.have_head) {
    cli_error("sweep: --resume: %s: %s", path, ferror(f) ? "read error" : rd.lineno == 0 ? "empty file" : "no header");
    goto bad;
  }
  if (!checked && check_head(path, m, o, head, rd.head, rd.head_line, &rd.rec, rd.have_rec, rec)) goto bad;
  fclose(f);
  cli_record_free(&rd.rec);
  return 0;
bad:
  fclose(f);
  cli_record_free(&rd.rec);
  return -1;
}

int cmd_sweep(int argc, char **argv)
{
  cli_opts o;
  mbd_model *m;
  mbd_gait *g = NULL;
  mbd_err err;
  mbd_sweep_point *pts = NULL;
  mbd_bifurcation bifs[MAX_BIFS];
  int nb = 0, rc = 1, ip, nv, npts = 0, arclength = 0;
  double v[MBD_GAIT_MAX_NV], ds = 0;
  char nbuf[160];
  const char *plot_path = NULL;
  int threads = 0, resume = 0, ndone = 0, kept = 0, block = 0, rank = 0, size = 1, sync_pending = 0;
  cli_record rec;
  cli_record_init(&rec, "sweep");
  /* --arclength, --ds X, --plot FILE, --threads N, --resume are taken out
   * before the common parser */
  {
    int k = 0;
    for (int i = 0; i < argc; i++) {
      if (strcmp(argv[i], "--arclength") == 0) {
        arclength = 1;
      } else if (strcmp(argv[i], "--resume") == 0) {
        resume = 1;
      } else if (strcmp(argv[i], "--threads") == 0 || strcmp(argv[i], "--block") == 0) {
        char *end = NULL;
        int thr = argv[i][2] == 't';
        long t = i + 1 < argc ? strtol(argv[i + 1], &end, 10) : 0;
        i++;
        if (t < 1 || t > (thr ? 1024 : 64) || !end || *end) {
          cli_error("sweep: %s: expected an integer in [1, %d]", thr ? "--threads" : "--block", thr ? 1024 : 64);
          return 2;
        }
        if (thr) threads = (int)t;
        else block = (int)t;
      } else if (strcmp(argv[i], "--plot") == 0 || strcmp(argv[i], "--ds") == 0) {
        if (i + 1 >= argc) {
          cli_error("sweep: option '%s' needs a value", argv[i]);
          return 2;
        }
        if (argv[i][2] == 'p') plot_path = argv[++i];
        else {
          char *end;
          ds = strtod(argv[++i], &end);
          if (*end || !(ds > 0)) {
            cli_error("sweep: --ds must be a positive number");
            return 2;
          }
        }
      } else if (strncmp(argv[i], "--plot=", 7) == 0) {
        plot_path = argv[i] + 7;
      } else {
        argv[k++] = argv[i];
      }
    }
    argc = k;
    plot_format pf;
    if (plot_path && plot_format_from_path(plot_path, &pf)) {
      cli_error("sweep: --plot %s: the file name must end in .svg, .png or .pdf", plot_path);
      return 2;
    }
    if (plot_path && plot_ready()) return 1;   /* before the work */
  }
  if (cli_parse(argc, argv, "sweep",
                "set method dt tol format guess jacobian map-steps max-iter param from to points out", &o))
    return 2;
  if (!o.param || !o.have_from || !o.have_to) {
    cli_error("sweep: --param NAME --from A --to B are required");
    return 2;
  }
  if (o.points == 0) o.points = 11;
  if (resume && (arclength || !o.out)) {
    cli_error("sweep: --resume continues a natural-continuation sweep written with --out FILE "
              "(not --arclength)");
    return 2;
  }
  /* under mpirun every rank runs this; a failure before the agreement point
   * below makes every rank stop there (see done:) */
  if (mbdmpi_start() < 0) return 1;
  rank = mbdmpi_rank();
  size = mbdmpi_size();
  sync_pending = 1;
  m = NULL;
  if (rank > 0 && !freopen("/dev/null", "w", stdout)) goto done;   /* rank 0 prints */
  cli_catch_sigint(rank == 0);   /* SIGINT is rank 0's */
  /* the output files can be written: checked before the work (rank 0 writes) */
  if (rank == 0 && ((o.out && cli_file_check(o.out)) || (plot_path && cli_file_check(plot_path)))) goto done;
  if (size > 1 && arclength) {
    cli_error("sweep: --arclength is not distributed over MPI ranks; run it without mpirun");
    rc = 2;
    goto done;
  }
  if (!(m = cli_load_status(&o, &rc))) goto done;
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
  pts = calloc((size_t)o.points * 2, sizeof *pts);   /* period-1, then period-2 branches */
  if (!pts) {
    cli_error("out of memory");
    goto done;
  }
  progress pr = {rank == 0 && isatty(2)};
  if (rank == 0 && make_record(&rec, m, cli_model_path(&o), &o, block, arclength, ds, v, nv, threads, size)) goto done;
  if (resume && rank == 0) {
    int r = read_csv(o.out, m, &o, &rec, nv, pts, &kept);
    if (r < 0) goto done;
    if (r == 1) fprintf(stderr, "mbd-run: sweep: --resume: %s does not exist yet: computing every point\n", o.out);
    else fprintf(stderr, "mbd-run: sweep: resuming %s: %d of %d points kept\n", o.out, kept, o.points);
  }
  /* the agreement point: every rank set up, the resumed points known */
  sync_pending = 0;
  if (!mbdmpi_all_ok(1)) goto done;
  if (mbdmpi_bcast_bytes(&kept, sizeof kept) || mbdmpi_bcast_bytes(pts, (size_t)kept * sizeof *pts)) {
    cli_error("sweep: MPI broadcast failed");
    goto done;
  }
  if (arclength) {
    mbd_arc_opts ao;
    mbd_arc_opts_default(&ao);
    ao.pmin = fmin(o.from, o.to);
    ao.pmax = fmax(o.from, o.to);
    ao.dir = o.to >= o.from ? 1 : -1;
    ao.ds = ds;   /* 0: automatic, p advances by (B − A)/(points − 1) at first */
    ao.max_points = o.points;
    mbd_gait_data(g)->p[ip] = o.from;
    if (mbd_gait_arclength(g, ip, &ao, v, pts, &npts, bifs, MAX_BIFS, &nb, show, &pr, &err) != MBD_OK) {
      cli_error("%s", err.msg);
      goto done;
    }
    if (pr.tty) fputc('\n', stderr);
  } else {
    mbd_sweep_opts so = {.threads = threads, .start = kept, .cancel = &cli_interrupted, .block = block};
    if (size > 1) {   /* the points of each block over the ranks; the cancel travels with them */
      so.rank = rank;
      so.nranks = size;
      so.share = mbdmpi_sweep_share;
      so.share_ctx = (void *)&cli_interrupted;
      so.cancel = NULL;
    }
    if (mbd_gait_sweep_run(g, &so, ip, o.from, o.to, o.points, v, pts, bifs, MAX_BIFS, &nb, show, &pr, &ndone,
                           &err) != MBD_OK) {
      cli_error("%s", err.msg);
      goto done;
    }
    npts = ndone;
    if (pr.tty && cli_interrupted) fputc('\n', stderr);
  }
  if (rank > 0) {   /* rank 0 writes */
    rc = 0;
    goto done;
  }
  int cut = !arclength && npts < o.points;   /* interrupted: no period-2 branch */
  const int nb1 = arclength ? 0 : nb;        /* the natural sweep's own bifurcations */
  /* branch switching at the first flip: the period-2 gait */
  for (int k = 0, n1 = cut ? 0 : nb; k < n1; k++) {
    if (bifs[k].kind != MBD_BIF_FLIP) continue;
    int n2 = 0, nb2 = 0, room = o.points;
    double pend = o.to;
    if (arclength && npts > 0) pend = fmin(fmax(pts[npts - 1].param, fmin(o.from, o.to)), fmax(o.from, o.to));
    if (room > 2 * o.points - npts) room = 2 * o.points - npts;
    if (mbd_gait_period2_branch(g, ip, &bifs[k], pend, o.from, room, pts + npts, &n2, bifs + nb, MAX_BIFS - nb,
                                &nb2, &err) != MBD_OK) {
      cli_error("sweep: period-2 branch: %s", err.msg);
    }
    npts += n2;
    nb += nb2;
    break;
  }
  if (plot_path && write_plot(plot_path, m, o.param, pts, npts, bifs, nb, g, ip)) goto done;
  int json = strcmp(o.format, "json") == 0, csv = strcmp(o.format, "csv") == 0;
  if (o.out) {
    cli_file cf;
    if (cli_file_open(&cf, o.out)) goto done;
    char oname[256];
    cli_record_output(o.out, oname, sizeof oname);
    write_csv(cf.f, m, o.param, nv, pts, npts, &rec, oname);
    if (cli_file_commit(&cf)) goto done;
  }
  if (csv) {
    write_csv(stdout, m, o.param, nv, pts, npts, &rec, "-");
  } else if (json) {
    printf("{");
    cli_record_json(stdout, &rec, "-", 0);
    printf(", \"model\": ");
    json_str(stdout, m->name);
    printf(", \"param\": ");
    json_str(stdout, o.param);
    printf(", ");
    json_independent(stdout, m);
    printf(", \"points\": [");
    for (int k = 0; k < npts; k++) {
      const mbd_sweep_point *p = &pts[k];
      printf("%s{\"param\": ", k ? ", " : "");
      json_num(stdout, p->param);
      printf(", \"branch\": ");
      json_str(stdout, branch_name(p->branch));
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
    printf(" %10s %8s %10s %10s %10s %9s\n", "max|lam|", "stable", "period", "length", "speed", "branch");
    for (int k = 0; k < npts; k++) {
      const mbd_sweep_point *p = &pts[k];
      printf("%12.6g", p->param);
      if (!p->ok) {
        printf("  no fixed point found\n");
        continue;
      }
      for (int i = 0; i < nv; i++) printf(" %12.8f", p->v[i]);
      printf(" %10.6f %8s %10.6f %10.6f %10.6f %9s\n", p->max_abs, p->stable ? "yes" : "no", p->period, p->length,
             p->period > 0 ? p->length / p->period : 0.0, branch_name(p->branch));
    }
    for (int k = 0; k < nb; k++) {
      printf("bifurcation: %s at %s = %.10g\n", mbd_bif_name(bifs[k].kind), o.param, bifs[k].param);
      if (k < nb1 && bifs[k].index >= 0 && bifs[k].index < npts && !pts[bifs[k].index].ok)
        printf("  (the branch turns back there: no fixed point on it past %s = %.10g; --arclength follows it)\n",
               o.param, bifs[k].param);
    }
  }
  rc = 0;
  {
    /* a sweep in which no point has a fixed point found nothing: exit 1 */
    int found = 0;
    for (int k = 0; k < npts; k++) found += pts[k].ok != 0;
    if (npts > 0 && !found) {
      cli_error("sweep: no fixed point was found at any of the %d points", npts);
      rc = 1;
    }
  }
  if (cut) {
    fprintf(stderr, "mbd-run: sweep: interrupted: %d of %d points computed%s\n", npts, o.points,
            o.out ? "; rerun with --resume to finish" : "");
    rc = 130;
  }
done:
  if (sync_pending) (void)mbdmpi_all_ok(0);   /* failed before the agreement: release the others */
  mbdmpi_stop();
  free(pts);
  cli_record_free(&rec);
  mbd_gait_free(g);
  mbd_model_free(m);
  return rc;
}
