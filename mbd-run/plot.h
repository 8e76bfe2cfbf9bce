/* mbd-run/plot.h — a small axis layer on cairo (linear axes with nice ticks,
 * axis labels with units, legends, markers, dashed lines) for SVG, PNG and
 * PDF files written atomically; and the trajectory recorder shared by
 * `mbd-run plot` and `mbd-run animate`.
 *
 * Usage:
 *   plot_doc *doc = plot_doc_open("angles.svg", PLOT_SVG, 640, 400);
 *   plot_axes a;
 *   plot_axes_init(&a, doc, 0, 0, 640, 400, "title", "t [s]", "angle [rad]");
 *   plot_axes_extend(&a, t, 1, y, 1, n);        (data ranges, as often as needed)
 *   plot_axes_begin(&a);                        (nice limits, frame, grid, ticks)
 *   plot_line(&a, t, 1, y, 1, n, plot_style_color(0), "phi1");
 *   plot_axes_end(&a);                          (legend)
 *   plot_doc_close(doc, 1);                     (1: commit, 0: discard)
 * Text is drawn by cairo as glyph outlines; the words of titles, axis labels
 * and legends are also stored as text in the file's metadata (an SVG <title>
 * and <desc>, the PDF title and keywords) so that they can be searched. */
#ifndef MBD_RUN_PLOT_H
#define MBD_RUN_PLOT_H

#include <cairo.h>

#include "libmbd/mbd.h"

typedef enum { PLOT_SVG = 0, PLOT_PNG, PLOT_PDF } plot_format;

/* "svg", "png", "pdf" -> format; -1 if none of them */
int plot_format_parse(const char *s, plot_format *f);
/* format from a file name's extension; -1 if it has none of the three */
int plot_format_from_path(const char *path, plot_format *f);
const char *plot_format_ext(plot_format f);

typedef struct plot_doc plot_doc;

/* cairo is not linked but opened on the first picture (mbd-run/cairo_dl.h),
 * so that runs drawing nothing do not load it.  0 when it can be opened,
 * else -1 after one error line; a command asked for a picture checks this
 * before its work and before it writes anything. */
int plot_ready(void);

/* A page of w x h points (PNG: pixels at 1.5 per point).  NULL with a
 * message on failure.  The file appears only at plot_doc_close(doc, 1). */
plot_doc *plot_doc_open(const char *path, plot_format fmt, double w, double h);
cairo_t *plot_doc_cairo(plot_doc *d);
/* words for the file's searchable metadata */
void plot_doc_title(plot_doc *d, const char *title);
void plot_doc_words(plot_doc *d, const char *text);
/* The run's record (record.h: cli_record_current) is written into the file
 * at close: an SVG <metadata id="mbd-run-record">, a PNG tEXt chunk
 * "mbd-run-record" after IHDR, the PDF subject (and its creation date is the
 * record's time).  Its output is the file's base name unless set here. */
void plot_doc_output(plot_doc *d, const char *name);
/* commit != 0: finish and rename into place; 0: discard.  Frees d. */
int plot_doc_close(plot_doc *d, int commit);

enum { PLOT_SOLID = 0, PLOT_DASHED, PLOT_DOTTED };
enum { PLOT_MARK_NONE = 0, PLOT_MARK_CIRCLE, PLOT_MARK_CROSS, PLOT_MARK_SQUARE };

typedef struct plot_style {
  double r, g, b;
  double width;            /* line width in points; 0: no line */
  int dash;                /* PLOT_SOLID / DASHED / DOTTED */
  int marker;              /* PLOT_MARK_* drawn at every point */
  double marker_size;
} plot_style;

plot_style plot_style_color(int i);   /* palette colour i, solid, 1.4 pt */
plot_style plot_style_dashed(int i);

#define PLOT_MAX_LEGEND 24

typedef struct plot_axes {
  plot_doc *doc;
  cairo_t *cr;
  double bx, by, bw, bh;   /* the panel's box on the page */
  double px, py, pw, ph;   /* the plotting area inside it */
  double xmin, xmax, ymin, ymax;
  int have_x, have_y;
  int equal;               /* equal scales on x and y */
  int flip_y;              /* y grows downward (a view from above the slope:
                              x to the right, the normal y towards the
                              reader, z = x × y down the page) */
  int fixed_x, fixed_y;    /* limits given: no nice rounding */
  int log_y;               /* y is log10 of the quantity (the caller takes the
                              logarithms): ticks at whole decades, labelled
                              with the quantity (1, 10, 100, 1e+04) */
  double xstep, ystep;
  char title[160], xlabel[80], ylabel[80];
  int nleg;
  char leg_label[PLOT_MAX_LEGEND][64];
  plot_style leg_style[PLOT_MAX_LEGEND];
} plot_axes;

void plot_axes_init(plot_axes *a, plot_doc *d, double x, double y, double w, double h,
                    const char *title, const char *xlabel, const char *ylabel);
/* widen the data ranges by the points (x[i*xs], y[i*ys]); NaNs are skipped */
void plot_axes_extend(plot_axes *a, const double *x, int xs, const double *y, int ys, int n);
void plot_axes_extend_xy(plot_axes *a, double x, double y);
void plot_axes_set_x(plot_axes *a, double lo, double hi);   /* exact limits */
void plot_axes_set_y(plot_axes *a, double lo, double hi);
void plot_axes_begin(plot_axes *a);
/* a polyline through the points; a NaN breaks it.  label NULL: no legend entry */
void plot_line(plot_axes *a, const double *x, int xs, const double *y, int ys, int n,
               plot_style s, const char *label);
void plot_vline(plot_axes *a, double x, plot_style s, const char *label);
void plot_hline(plot_axes *a, double y, plot_style s, const char *label);
void plot_circle(plot_axes *a, double cx, double cy, double r, plot_style s, const char *label);
/* a filled rectangle [x0, x1] x [y0, y1] in data coordinates, no outline;
 * its legend entry is a filled square swatch */
void plot_rect(plot_axes *a, double x0, double y0, double x1, double y1, plot_style s,
               const char *label);
void plot_legend_add(plot_axes *a, plot_style s, const char *label);
void plot_axes_end(plot_axes *a);

/* ---- the trajectory recorder (mbd-run/cmd_plot.c) ---- */

typedef struct plot_event {
  double t;
  int contact;
  int is_step;
} plot_event;

/* One row per observer call (start, every accepted step, before and after
 * every event):  t | q (nq) | qd (nq) | force per component (ncomp; NaN when
 * the contact is not enforced) | normal gap per contact (nc) | kinetic |
 * potential | draw outputs (m->n_draw) | active flags per contact (nc). */
/* What a trace holds in memory is bounded whatever --steps asks for: at
 * most PLOT_TRACE_MAX_ROWS rows (when full, every other group of samples is
 * dropped — a group is the samples at one time, e.g. before and after an
 * impact — and from then on one group in `stride` is kept; the last sample
 * is always kept) and the first PLOT_TRACE_MAX_EVENTS impacts (nev_total
 * counts them all). */
#define PLOT_TRACE_MAX_ROWS 65536
#define PLOT_TRACE_MAX_EVENTS 4096
typedef struct plot_trace {
  const mbd_model *m;
  int ncol;
  int col_q, col_qd, col_f, col_gap, col_ke, col_pe, col_draw, col_act;
  double *rows;
  long *gid;               /* the group of each row */
  int n, cap;
  long n_in, group;        /* samples seen, groups seen */
  long stride;             /* one group in stride is kept */
  double t_in;             /* time of the last sample seen */
  double *last;            /* the last sample seen (ncol) */
  int last_kept;
  plot_event *ev;
  int nev, capev;
  long nev_total;
  int steps_done, steps_goal;
  int oom;
  mbd_data *scratch;
  double *draw_work;
  void *progress;          /* cli_progress or NULL */
} plot_trace;

/* Say on stdout what the memory bound left out (nothing when it was not
 * reached). */
void plot_trace_note(const plot_trace *tr);

/* Options shared by plot and animate (pulled out of argv before cli_parse). */
typedef struct plot_cli {
  const char *format;      /* svg|png|pdf (plot) */
  int fixedpoint;          /* start from the fixed point */
  const char *slope_param; /* animate: rotate the view by this parameter */
} plot_cli;

/* Remove --format X, --fixedpoint, --slope-param X from argv (in place);
 * returns the new argc, or -1 on a missing value. */
int plot_cli_extract(int argc, char **argv, const char *cmd, plot_cli *pc);

/* Load, set up the start state (initial or fixed point), simulate `steps`
 * steps (or until tmax) recording into tr.  Returns 0 when the run worked
 * (whatever its outcome, in *outcome), else prints the error and returns 1. */
typedef struct cli_opts cli_opts;
int plot_trace_run(const cli_opts *o, const plot_cli *pc, mbd_model *m, plot_trace *tr,
                   mbd_sim_result *res, const char *label);
void plot_trace_free(plot_trace *tr);

/* Joint types of the model's coordinates (1 = slide, 0 = hinge), read from
 * the model file; and the slope expression's parameter (or NULL). */
int plot_joint_types(const char *path, const mbd_model *m, int *slide, char *slope, size_t slope_size);

int cmd_plot(int argc, char **argv);
int cmd_animate(int argc, char **argv);

/* the eigenvalue plot of `stability --plot` / `fixedpoint --plot` */
int plot_eigenvalues(const char *path, const mbd_model *m, int n, const double *re, const double *im,
                     double max_abs, int stable);   /* stable < 0: not a fixed point, no verdict */

#endif
