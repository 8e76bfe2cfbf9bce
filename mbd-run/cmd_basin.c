/* mbd-run/cmd_basin.c — `mbd-run basin`: the basin of attraction of the
 * fixed point on a 2D slice of the Poincaré section (libmbd/gait/basin.h).
 *
 *   mbd-run basin MODEL --x VAR:A:B:NX --y VAR:C:D:NY [--steps 30] [--tol 1e-6]
 *                 [--guess a,b,c] [--out basin.csv] [--resume] [--threads N]
 *                 [--set p=v]... [--method rk4|dopri] [--dt DT] [--map-steps K]
 *                 [--jacobian forward|central] [--max-iter N]
 *
 * VAR is one of the section's independent variables (phi1, phi1', ...).  The
 * fixed point v* is found first by Newton from --guess (else the model's
 * suggested guess, else its initial state) and printed; the other
 * independent variables are held at v*.  The CSV (default basin.csv) has one
 * row per cell, row by row (iy outer, ix inner), at the cell centres:
 *   ix,iy,x,y,class,fail,steps
 * (RFC 4180: a fail label with a comma or a quote is quoted)
 * class: converged | fell | other-cycle | undecided | error | not-computed;
 * fail: the fail condition's name, lost-contact:CONTACT, stopped[:CONTACT],
 * timeout (fell), period-P (other-cycle), the error code (error), else empty.
 * It is written to a temporary file in the same directory and renamed when
 * complete.  SIGINT stops cleanly: the cells being computed are finished,
 * the file is written with the rest "not-computed", and the exit status is
 * 130 (a second SIGINT kills at once).  The file begins with the run's
 * record (record.h: "# key=value" lines: the model file's SHA-256, the
 * compiled parameters, the grid, --steps, --tol, the cells' integrator, v*).
 * --resume reads an existing file whose record equals this run's (else it
 * is refused, naming the key), keeps its computed cells and computes only
 * the others; the result equals an uninterrupted run byte for byte.
 * --tol here is the basin's convergence tolerance, not the integrator's.
 * A progress bar goes to stderr when it is a terminal.
 *
 * Built with ./configure --with-mpi and started by mpirun, the cells are
 * distributed over the ranks (cell k = j·nx + i on rank k % size; mpi.h):
 * rank 0 finds v*, reads --resume, prints, shows the progress of all ranks,
 * handles SIGINT (the other ranks ignore it and are told) and writes the
 * CSV, which is the serial file byte for byte.
 *
 * TODO(issue 7): --plot basin.png through the plotting layer. */
#include <errno.h>
#include <math.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "libmbd/gait/basin.h"
#include "mbd-run/cli.h"
#include "mbd-run/plot.h"
#include "mbd-run/record.h"

#include "mbd-run/mpi.h"

int cmd_basin(int argc, char **argv);
int cmd_basin_mpi(void);

/* 1 when built with MPI (mbd-run --version says "features: mpi") */
int cmd_basin_mpi(void)
{
#ifdef MBD_HAVE_MPI
  return 1;
#else
  return 0;
#endif
}

typedef struct axis {
  const char *text;
  char name[128];
  double a, b;
  int n;
} axis;

static int parse_axis(const char *text, axis *ax, const char *what)
{
  const char *c3 = strrchr(text, ':'), *c2 = NULL, *c1 = NULL;
  char buf[64], *end;
  ax->text = text;
  if (c3) {
    for (const char *q = c3 - 1; q >= text; q--)
      if (*q == ':') {
        if (!c2) c2 = q;
        else {
          c1 = q;
          break;
        }
      }
  }
  if (!c1 || c1 == text || (size_t)(c1 - text) >= sizeof ax->name) {
    cli_error("basin: %s %s: expected VAR:A:B:N (e.g. phi1:0.1:0.3:50)", what, text);
    return -1;
  }
  memcpy(ax->name, text, (size_t)(c1 - text));
  ax->name[c1 - text] = '\0';
  const char *parts[2] = {c1 + 1, c2 + 1};
  size_t lens[2] = {(size_t)(c2 - c1 - 1), (size_t)(c3 - c2 - 1)};
  double *dst[2] = {&ax->a, &ax->b};
  for (int i = 0; i < 2; i++) {
    if (lens[i] == 0 || lens[i] >= sizeof buf) goto bad;
    memcpy(buf, parts[i], lens[i]);
    buf[lens[i]] = '\0';
    errno = 0;
    *dst[i] = strtod(buf, &end);
    if (*end || errno == ERANGE || !isfinite(*dst[i])) goto bad;
  }
  errno = 0;
  long n = strtol(c3 + 1, &end, 10);
  if (end == c3 + 1 || *end || errno == ERANGE || n < 1 || n > 100000) goto bad;
  ax->n = (int)n;
  if (ax->a == ax->b) {
    cli_error("basin: %s %s: the range is empty", what, text);
    return -1;
  }
  return 0;
bad:
  cli_error("basin: %s %s: expected VAR:A:B:N with finite A != B and an integer 1 <= N <= 100000",
            what, text);
  return -1;
}

/* index of a state name among the section's independent variables */
static int find_indep(const mbd_model *m, const char *name)
{
  int st = mbd_model_find_state(m, name);
  if (st < 0) return -1;
  for (int i = 0; i < m->section.n_indep; i++)
    if (m->section.indep[i] == st) return i;
  return -1;
}

static void indep_list(const mbd_model *m, char *buf, size_t size)
{
  char nb[160];
  size_t len = 0;
  buf[0] = '\0';
  for (int i = 0; i < m->section.n_indep && len < size; i++)
    len += (size_t)snprintf(buf + len, size - len, "%s%s", i ? ", " : "",
                            mbd_model_state_name(m, m->section.indep[i], nb, sizeof nb));
}

typedef struct bar {
  int tty, shown;
} bar;

static int show(void *ctx, long done, long total)
{
  bar *b = ctx;
  if (!b->tty) return 0;
  int w = 40, k = (int)(done * w / total), pct = (int)(done * 100 / total);
  if (pct == b->shown && done != total) return 0;
  b->shown = pct;
  fprintf(stderr, "\r[%.*s%*s] %ld/%ld cells", k, "########################################", w - k, "",
          done, total);
  if (done == total) fputc('\n', stderr);
  fflush(stderr);
  return 0;
}

/* ---- the basin image: one colour per class (per fail condition, per
 * period), runs of equal cells in a row drawn as one rectangle, v* marked ---- */

#define PLOT_KINDS 20

typedef struct kind {
  int cls;
  char label[96];
  long n;
} kind;

static int kind_of(kind *k, int *nk, const mbd_model *m, const mbd_basin_cell *c)
{
  char lab[96];
  mbd_basin_fail_label(m, c, lab, sizeof lab);
  for (int i = 0; i < *nk; i++)
    if (k[i].cls == c->cls && strcmp(k[i].label, lab) == 0) return i;
  if (*nk == PLOT_KINDS) return -1;   /* drawn in the class's first colour, unlabelled */
  k[*nk].cls = c->cls;
  snprintf(k[*nk].label, sizeof k[*nk].label, "%s", lab);
  k[*nk].n = 0;
  return (*nk)++;
}

static plot_style kind_style(const kind *k, int i)
{
  static const double conv[3] = {0.173, 0.627, 0.173}, undec[3] = {0.75, 0.75, 0.75},
                      error[3] = {0.1, 0.1, 0.1};
  static const double fell[][3] = {{0.839, 0.153, 0.157}, {1.0, 0.498, 0.055}, {0.549, 0.337, 0.294},
                                   {0.890, 0.467, 0.761}, {0.737, 0.741, 0.133}};
  static const double cyc[][3] = {{0.122, 0.467, 0.706}, {0.580, 0.404, 0.741}, {0.090, 0.745, 0.812}};
  const double *rgb = undec;
  int rank = 0;   /* the how-many-th kind of this class */
  for (int j = 0; j < i; j++) rank += k[j].cls == k[i].cls;
  switch (k[i].cls) {
  case MBD_BASIN_CONVERGED: rgb = conv; break;
  case MBD_BASIN_FELL: rgb = fell[rank % 5]; break;
  case MBD_BASIN_OTHER_CYCLE: rgb = cyc[rank % 3]; break;
  case MBD_BASIN_ERROR: rgb = error; break;
  default: break;
  }
  plot_style st = plot_style_color(0);
  st.r = rgb[0];
  st.g = rgb[1];
  st.b = rgb[2];
  return st;
}

static int write_plot(const char *path, const mbd_model *m, const mbd_basin_spec *s,
                      const mbd_basin_cell *cells, const double *vstar, const char *xname,
                      const char *yname)
{
  plot_format pf;
  kind k[PLOT_KINDS];
  int nk = 0;
  char title[256], lab[PLOT_KINDS][128];
  if (plot_format_from_path(path, &pf)) return -1;   /* checked before the work */
  long total = (long)s->nx * s->ny;
  int *ki = malloc(sizeof(int) * (size_t)total);
  if (!ki) {
    cli_error("out of memory");
    return -1;
  }
  /* kinds in a fixed order: converged first, then by class, then first appearance */
  for (int cls = MBD_BASIN_CONVERGED; cls <= MBD_BASIN_ERROR; cls++)
    for (long c = 0; c < total; c++)
      if (cells[c].cls == cls) kind_of(k, &nk, m, &cells[c]);
  for (long c = 0; c < total; c++) {
    ki[c] = cells[c].cls == MBD_BASIN_NOT_COMPUTED ? -2 : kind_of(k, &nk, m, &cells[c]);
    if (ki[c] >= 0) k[ki[c]].n++;
  }
  plot_doc *doc = plot_doc_open(path, pf, 640, 520);
  if (!doc) {
    free(ki);
    return -1;
  }
  snprintf(title, sizeof title, "%s: basin of attraction (%d x %d cells, at most %d steps, tol %g)",
           m->name, s->nx, s->ny, s->steps, s->tol);
  plot_doc_title(doc, title);
  plot_axes a;
  plot_axes_init(&a, doc, 0, 0, 640, 520, title, xname, yname);
  plot_axes_set_x(&a, fmin(s->x0, s->x1), fmax(s->x0, s->x1));
  plot_axes_set_y(&a, fmin(s->y0, s->y1), fmax(s->y0, s->y1));
  plot_axes_begin(&a);
  double dx = (s->x1 - s->x0) / s->nx, dy = (s->y1 - s->y0) / s->ny;
  for (int j = 0; j < s->ny; j++)
    for (int i = 0; i < s->nx;) {
      int kk = ki[(long)j * s->nx + i], i1 = i + 1;
      while (i1 < s->nx && ki[(long)j * s->nx + i1] == kk) i1++;
      if (kk != -2) {
        plot_style st = kk >= 0 ? kind_style(k, kk) : plot_style_color(7);
        plot_rect(&a, s->x0 + i * dx, s->y0 + j * dy, s->x0 + i1 * dx, s->y0 + (j + 1) * dy, st, NULL);
      }
      i = i1;
    }
  for (int i = 0; i < nk; i++) {
    if (k[i].label[0]) snprintf(lab[i], sizeof lab[i], "%s: %s (%ld)", mbd_basin_class_name(k[i].cls), k[i].label, k[i].n);
    else snprintf(lab[i], sizeof lab[i], "%s (%ld)", mbd_basin_class_name(k[i].cls), k[i].n);
    plot_style st = kind_style(k, i);
    st.width = 0;
    st.marker = PLOT_MARK_SQUARE;
    st.marker_size = 4.5;
    plot_legend_add(&a, st, lab[i]);
  }
  plot_style mk = plot_style_color(0);
  mk.r = mk.g = mk.b = 0.0;
  mk.width = 0;
  mk.marker = PLOT_MARK_CROSS;
  mk.marker_size = 5;
  double px = vstar[s->ix], py = vstar[s->iy];
  plot_line(&a, &px, 1, &py, 1, 1, mk, "fixed point");
  plot_axes_end(&a);
  free(ki);
  return plot_doc_close(doc, 1) ? -1 : 0;
}

static const char header[] = "ix,iy,x,y,class,fail,steps";

/* the run's record (record.h): everything that decides the cells */
static int make_record(cli_record *r, const mbd_model *m, const char *path, const mbd_basin_spec *s,
                       const char *xname, const char *yname, const mbd_gait_opts *co, const double *vstar,
                       int nv, const mbd_gait_opts *newton)
{
  char g0[32], g1[32];
  cli_record_init(r, "basin");
  if (cli_record_model(r, m, path)) return -1;
  cli_record_add(r, "x", "%s:%s:%s:%d", xname, cli_record_g(s->x0, g0), cli_record_g(s->x1, g1), s->nx);
  cli_record_add(r, "y", "%s:%s:%s:%d", yname, cli_record_g(s->y0, g0), cli_record_g(s->y1, g1), s->ny);
  cli_record_add(r, "steps", "%d", s->steps);
  cli_record_add(r, "tol", "%s", cli_record_g(s->tol, g0));
  cli_record_add(r, "max_period", "%d", s->max_period);
  cli_record_add(r, "cycle_sep", "%s", cli_record_g(s->cycle_sep, g0));
  cli_record_sim(r, "cells", &co->sim);
  cli_record_add(r, "map_steps", "%d", co->map_steps);
  /* Newton's settings for v* (from --guess or the model's start), then v* */
  cli_record_sim(r, "newton", &newton->sim);
  cli_record_add(r, "jacobian", "%s", mbd_jac_name(newton->jac));
  cli_record_add(r, "fd_step", "%s", cli_record_g(newton->fd_step, g0));
  cli_record_add(r, "max_iter", "%d", newton->max_iter);
  cli_record_add(r, "newton_tol", "%s", cli_record_g(newton->tol, g0));
  cli_record_vec(r, "vstar", vstar, nv);
  /* notes: no number depends on them */
  if (s->threads > 0) cli_record_add(r, "threads", "%d", s->threads);
  else cli_record_add(r, "threads", "auto");
  cli_record_add(r, "mpi_ranks", "%d", mbdmpi_size());
  if (r->oom) {
    cli_error("out of memory");
    return -1;
  }
  return 0;
}

static void write_csv(FILE *f, const mbd_model *m, const mbd_basin_spec *s, const mbd_basin_cell *c,
                      const cli_record *rec, const char *output)
{
  char lab[160];
  fprintf(f, "%s\n", header);
  cli_record_write(f, rec, output);   /* after the column names (record.h) */
  for (int j = 0; j < s->ny; j++)
    for (int i = 0; i < s->nx; i++) {
      const mbd_basin_cell *q = &c[(size_t)j * s->nx + i];
      fprintf(f, "%d,%d,%.12g,%.12g,%s,", i, j, mbd_basin_x(s, i), mbd_basin_y(s, j),
              mbd_basin_class_name(q->cls));
      cli_csv_field(f, mbd_basin_fail_label(m, q, lab, sizeof lab));   /* a name may hold a comma */
      fprintf(f, ",%d\n", q->steps);
    }
}

/* the file's record (checked first: it names what differs), then its column names */
static int check_head(const char *path, const char *head, long head_line, const cli_record *frec, int have_rec,
                      const cli_record *rec)
{
  char shown[160];
  if (cli_record_check(frec, have_rec, rec, path)) return -1;
  if (strcmp(head, header) != 0) {
    cli_text_quote(head, shown, sizeof shown);
    cli_error("basin: --resume: %s:%ld: not a basin CSV: the header is '%s', expected '%s'", path, head_line, shown,
              header);
    return -1;
  }
  return 0;
}

/* Read a (partial) CSV of the same run into cells: its record must equal
 * this run's (rec).  1: no such file. */
static int read_csv(const char *path, const mbd_model *m, const mbd_basin_spec *s, const cli_record *rec,
                    mbd_basin_cell *cells, long *kept)
{
  FILE *f = fopen(path, "r");
  char line[4096], xs[64], ys[64], shown[160];
  long rows = 0;
  unsigned char *seen;
  mbd_err err;
  cli_resume_csv rd;
  int checked = 0;
  *kept = 0;
  if (!f) {
    if (errno == ENOENT) return 1;
    cli_error("basin: --resume: %s: %s", path, strerror(errno));
    return -1;
  }
  seen = calloc((size_t)s->nx * s->ny, 1);
  if (!seen) {
    fclose(f);
    cli_error("out of memory");
    return -1;
  }
  cli_resume_init(&rd, f, "basin", path);
  for (;;) {
    int got = cli_resume_row(&rd, line, sizeof line);
    if (got < 0) goto bad;
    if (got == 0) break;
    if (!checked) {
      if (check_head(path, rd.head, rd.head_line, &rd.rec, rd.have_rec, rec)) goto bad;
      checked = 1;
    }
    char *fld[8];
    int nf = cli_csv_split(line, fld, 7);
    if (nf != 7) {
      cli_error("basin: --resume: %s:%ld: expected 7 fields%s", path, rd.lineno, nf < 0 ? " (bad quoting)" : "");
      goto bad;
    }
    char *end;
    long ix = strtol(fld[0], &end, 10);
    if (*end || end == fld[0]) ix = -1;
    long iy = strtol(fld[1], &end, 10);
    if (*end || end == fld[1]) iy = -1;
    errno = 0;
    long st = strtol(fld[6], &end, 10);
    if (*end || end == fld[6] || errno == ERANGE || st < 0 || st > 1000000) {
      cli_text_quote(fld[6], shown, sizeof shown);
      cli_error("basin: --resume: %s:%ld: steps '%s' is not an integer in [0, 1000000]", path, rd.lineno, shown);
      goto bad;
    }
    if (ix < 0 || ix >= s->nx || iy < 0 || iy >= s->ny) {
      cli_error("basin: --resume: %s:%ld: cell (%s, %s) is not on the %d x %d grid", path, rd.lineno,
                fld[0], fld[1], s->nx, s->ny);
      goto bad;
    }
    snprintf(xs, sizeof xs, "%.12g", mbd_basin_x(s, (int)ix));
    snprintf(ys, sizeof ys, "%.12g", mbd_basin_y(s, (int)iy));
    if (strcmp(xs, fld[2]) != 0 || strcmp(ys, fld[3]) != 0) {
      cli_error("basin: --resume: %s:%ld: cell (%ld, %ld) is at (%s, %s), this grid has it at (%s, %s): "
                "not the same --x/--y", path, rd.lineno, ix, iy, fld[2], fld[3], xs, ys);
      goto bad;
    }
    size_t k = (size_t)iy * s->nx + (size_t)ix;
    if (seen[k]) {
      cli_error("basin: --resume: %s:%ld: cell (%ld, %ld) appears twice", path, rd.lineno, ix, iy);
      goto bad;
    }
    seen[k] = 1;
    if (mbd_basin_cell_parse(m, fld[4], fld[5], (int)st, &cells[k], &err) != MBD_OK) {
      cli_error("basin: --resume: %s:%ld: %s", path, rd.lineno, err.msg);
      goto bad;
    }
    if (cells[k].cls != MBD_BASIN_NOT_COMPUTED) (*kept)++;
    rows++;
  }
  if (ferror(f) || !rd.have_head) {
    cli_error("basin: --resume: %s: %s", path, ferror(f) ? "read error" : rd.lineno == 0 ? "empty file" : "no header");
    goto bad;
  }
  if (!checked && check_head(path, rd.head, rd.head_line, &rd.rec, rd.have_rec, rec)) goto bad;
  fclose(f);
  free(seen);
  cli_record_free(&rd.rec);
  (void)rows;
  return 0;
bad:
  fclose(f);
  free(seen);
  cli_record_free(&rd.rec);
  return -1;
}

int cmd_basin(int argc, char **argv)
{
  cli_opts o;
  mbd_model *m = NULL;
  mbd_gait *g = NULL;
  mbd_basin_cell *cells = NULL;
  mbd_basin_spec s;
  mbd_fp_result fp;
  mbd_err err;
  axis ax = {0}, ay = {0};
  const char *out = "basin.csv", *plot_path = NULL;
  int have_x = 0, have_y = 0, resume = 0, rc = 1, nv, start;
  double v[MBD_GAIT_MAX_NV];
  char nb[160], list[512];
  char **rest = NULL;
  int nrest = 0, rank = 0, sync_pending = 0;
  cli_record rec;
  cli_record_init(&rec, "basin");

  /* under mpirun: every rank runs this; a failure before the one agreement
   * point below makes every rank stop there (see done:) */
  if (mbdmpi_start() < 0) return 1;
  rank = mbdmpi_rank();
  sync_pending = 1;
  if (rank > 0 && !freopen("/dev/null", "w", stdout)) goto done;   /* rank 0 prints */
  if (!(rest = calloc((size_t)argc + 1, sizeof *rest))) {
    cli_error("out of memory");
    goto done;
  }
  mbd_basin_spec_default(&s);
  /* the basin's own options; the rest go to cli_parse */
  for (int i = 0; i < argc; i++) {
    const char *a = argv[i], *val = NULL;
    static const char *const own[] = {"x", "y", "steps", "tol", "out", "threads", "resume", "plot"};
    int which = -1;
    size_t len = 0;
    if (strncmp(a, "--", 2) == 0) {
      const char *eq = strchr(a + 2, '=');
      len = eq ? (size_t)(eq - a - 2) : strlen(a + 2);
      for (int w = 0; w < (int)(sizeof own / sizeof own[0]); w++)
        if (strlen(own[w]) == len && strncmp(a + 2, own[w], len) == 0) which = w;
      if (which >= 0 && which != 6) {   /* all but --resume take a value */
        if (eq) val = eq + 1;
        else if (i + 1 < argc) val = argv[++i];
        else {
          cli_error("basin: option '--%s' needs a value", own[which]);
          rc = 2;
          goto done;
        }
      }
    }
    char *end;
    switch (which) {
    case -1:
      rest[nrest++] = argv[i];
      break;
    case 0:
    case 1:
      if (parse_axis(val, which == 0 ? &ax : &ay, which == 0 ? "--x" : "--y")) {
        rc = 2;
        goto done;
      }
      if (which == 0) have_x = 1;
      else have_y = 1;
      break;
    case 2: {
      errno = 0;
      long n = strtol(val, &end, 10);
      if (end == val || *end || errno == ERANGE || n < 0 || n > 100000) {
        cli_error("basin: --steps %s: expected an integer in [0, 100000]", val);
        rc = 2;
        goto done;
      }
      s.steps = (int)n;
      break;
    }
    case 3:
      errno = 0;
      s.tol = strtod(val, &end);
      if (end == val || *end || errno == ERANGE || !(s.tol > 0.0) || !isfinite(s.tol) || s.tol > 1.0) {
        cli_error("basin: --tol %s: expected 0 < tol <= 1", val);
        rc = 2;
        goto done;
      }
      break;
    case 4:
      out = val;
      break;
    case 5: {
      errno = 0;
      long n = strtol(val, &end, 10);
      if (end == val || *end || errno == ERANGE || n < 1 || n > 1024) {
        cli_error("basin: --threads %s: expected an integer in [1, 1024]", val);
        rc = 2;
        goto done;
      }
      s.threads = (int)n;
      break;
    }
    case 6:
      if (a[2 + len] == '=') {
        cli_error("basin: --resume takes no value");
        rc = 2;
        goto done;
      }
      resume = 1;
      break;
    case 7:
      plot_path = val;
      break;
    }
  }
  if (cli_parse(nrest, rest, "basin", "set method dt guess jacobian map-steps max-iter", &o)) {
    rc = 2;
    goto done;
  }
  if (!have_x || !have_y) {
    cli_error("basin: --x VAR:A:B:NX and --y VAR:C:D:NY are required");
    rc = 2;
    goto done;
  }
  if ((double)ax.n * (double)ay.n > 1e8) {
    cli_error("basin: %d x %d cells is too many", ax.n, ay.n);
    rc = 2;
    goto done;
  }
  cli_catch_sigint(rank == 0);   /* SIGINT is rank 0's */
  plot_format pf;
  if (plot_path && plot_format_from_path(plot_path, &pf)) {
    cli_error("basin: --plot %s: the file name must end in .svg, .png or .pdf", plot_path);
    rc = 2;
    goto done;
  }
  /* the output files can be written: checked before the work (rank 0 writes) */
  if (rank == 0 && (cli_file_check(out) || (plot_path && (plot_ready() || cli_file_check(plot_path)))))
    goto done;

  /* --codegen auto weighs the grid's work: up to --steps maps a cell */
  if (o.points <= 0) o.points = ax.n * ay.n;
  if (!(m = cli_load_status(&o, &rc))) goto done;
  if (!(g = mbd_gait_alloc(m, &o.gait, &err))) {
    cli_error("%s", err.msg);
    goto done;
  }
  nv = mbd_gait_nv(g);
  indep_list(m, list, sizeof list);
  s.ix = find_indep(m, ax.name);
  s.iy = find_indep(m, ay.name);
  if (s.ix < 0 || s.iy < 0) {
    cli_error("basin: '%s' is not an independent variable of the section of %s (%s)",
              s.ix < 0 ? ax.name : ay.name, m->file, list);
    rc = 2;
    goto done;
  }
  if (s.ix == s.iy) {
    cli_error("basin: --x and --y are the same variable '%s'", ax.name);
    rc = 2;
    goto done;
  }
  s.x0 = ax.a;
  s.x1 = ax.b;
  s.nx = ax.n;
  s.y0 = ay.a;
  s.y1 = ay.b;
  s.ny = ay.n;

  /* v*: Newton from --guess, the model's guess or its initial state (rank 0) */
  if (rank == 0 && (start = cli_start_point(&o, m, g, 1, "--guess", v, &err)) != 0) {
    if (start == 2) rc = 2;
    else cli_error("%s", err.msg);
    goto done;
  }
  if (rank == 0 && (mbd_gait_fixedpoint(g, v, &fp, NULL, NULL, &err) != MBD_OK || !fp.converged)) {
    cli_error("basin: no fixed point: %s", err.msg);
    goto done;
  }
  if (rank == 0) printf("fixed point v* (%d Newton iterations, %s):\n", fp.iterations, fp.stable ? "stable" : "unstable");
  for (int i = 0; i < nv; i++)
    printf("  %-10s = %15.10f\n", mbd_model_state_name(m, m->section.indep[i], nb, sizeof nb), v[i]);

  cells = calloc((size_t)s.nx * s.ny, sizeof *cells);
  if (!cells) {
    cli_error("out of memory");
    goto done;
  }
  /* the cells: dopri at tol/100 unless --method or --dt chose otherwise */
  mbd_gait_opts co = o.gait;
  if (!o.have_method && !o.have_dt) mbd_basin_integrator_default(&co.sim, s.tol);
  if (rank == 0 && make_record(&rec, m, cli_model_path(&o), &s, ax.name, ay.name, &co, v, nv, &o.gait)) goto done;
  if (resume && rank == 0) {
    long kept;
    int r = read_csv(out, m, &s, &rec, cells, &kept);
    if (r < 0) goto done;
    if (r == 1) fprintf(stderr, "mbd-run: basin: --resume: %s does not exist yet: computing every cell\n", out);
    else printf("resuming %s: %ld of %ld cells kept\n", out, kept, (long)s.nx * s.ny);
  }

  /* the agreement point: every rank set up, v* and the resumed cells known */
  sync_pending = 0;
  if (!mbdmpi_all_ok(1)) goto done;
  if (mbdmpi_bcast_doubles(v, nv) || mbdmpi_bcast_cells(cells, (long)s.nx * s.ny)) {
    cli_error("basin: MPI broadcast failed");
    goto done;
  }

  bar b = {rank == 0 && isatty(2), -1};
  long ndone = 0;
  if (co.sim.method == MBD_INTEG_DOPRI5)
    printf("cells: %s, rtol = atol = %g\n", mbd_integ_name(co.sim.method), co.sim.rtol);
  else
    printf("cells: %s, dt = %g\n", mbd_integ_name(co.sim.method), co.sim.dt);
  fflush(stdout);   /* the cells start now (a script may wait for this line) */
  if (mbdmpi_basin(m, &co, mbd_gait_data(g)->p, v, &s, cells, show, &b, &cli_interrupted, &ndone,
                &err) != MBD_OK) {
    cli_error("%s", err.msg);
    goto done;
  }
  if (b.tty && cli_interrupted) fputc('\n', stderr);
  if (rank != 0) {   /* rank 0 writes */
    rc = 0;
    goto done;
  }

  cli_file cf;
  if (cli_file_open(&cf, out)) goto done;
  char oname[256];
  cli_record_output(out, oname, sizeof oname);
  write_csv(cf.f, m, &s, cells, &rec, oname);
  if (cli_file_commit(&cf)) goto done;
  char xl[160], yl[160];
  if (plot_path && write_plot(plot_path, m, &s, cells, v,
                              mbd_model_state_name(m, m->section.indep[s.ix], xl, sizeof xl),
                              mbd_model_state_name(m, m->section.indep[s.iy], yl, sizeof yl)))
    goto done;

  long count[6] = {0};
  for (long k = 0; k < (long)s.nx * s.ny; k++)
    if (cells[k].cls >= 0 && cells[k].cls < 6) count[cells[k].cls]++;
  printf("%d x %d cells (%s x %s), at most %d maps, tol %g:\n", s.nx, s.ny, ax.name, ay.name, s.steps, s.tol);
  for (int c = MBD_BASIN_CONVERGED; c <= MBD_BASIN_ERROR; c++)
    printf("  %-12s %ld\n", mbd_basin_class_name(c), count[c]);
  if (count[0]) printf("  %-12s %ld\n", mbd_basin_class_name(MBD_BASIN_NOT_COMPUTED), count[0]);
  printf("written to %s%s%s\n", out, plot_path ? " and " : "", plot_path ? plot_path : "");
  if (cli_interrupted) {
    fprintf(stderr, "mbd-run: basin: interrupted: %ld of %ld cells computed; rerun with --resume to finish\n",
            ndone, (long)s.nx * s.ny);
    rc = 130;
    goto done;
  }
  rc = 0;
done:
  if (sync_pending) (void)mbdmpi_all_ok(0);   /* failed before the agreement: release the others */
  mbdmpi_stop();
  free(rest);
  free(cells);
  cli_record_free(&rec);
  mbd_gait_free(g);
  mbd_model_free(m);
  return rc;
}
