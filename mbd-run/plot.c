/* mbd-run/plot.c — the axis layer on cairo (see plot.h). */
#include "mbd-run/plot.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "mbd-run/cairo_dl.h"
#include "mbd-run/cli.h"
#include "mbd-run/record.h"

#define FONT "DejaVu Sans"
#define PNG_SCALE 1.5
#ifndef M_PI
#define M_PI 3.14159265358979323846
#endif

struct plot_doc {
  plot_format fmt;
  double w, h;
  cli_file cf;
  cairo_surface_t *surf;
  cairo_t *cr;
  /* SVG and PDF output is collected here and written at close */
  unsigned char *buf;
  size_t len, cap;
  int oom;
  char title[256];
  char *words;
  size_t nwords, capwords;
  char output[512];   /* the record's output: the file's name (plot_doc_output) */
};

int plot_format_parse(const char *s, plot_format *f)
{
  if (!s) return -1;
  if (strcmp(s, "svg") == 0) *f = PLOT_SVG;
  else if (strcmp(s, "png") == 0) *f = PLOT_PNG;
  else if (strcmp(s, "pdf") == 0) *f = PLOT_PDF;
  else return -1;
  return 0;
}

int plot_format_from_path(const char *path, plot_format *f)
{
  const char *dot = strrchr(path, '.');
  char ext[8];
  size_t i;
  if (!dot || strlen(dot + 1) >= sizeof ext) return -1;
  for (i = 0; dot[1 + i]; i++) {
    char c = dot[1 + i];
    ext[i] = (char)(c >= 'A' && c <= 'Z' ? c - 'A' + 'a' : c);
  }
  ext[i] = '\0';
  return plot_format_parse(ext, f);
}

const char *plot_format_ext(plot_format f)
{
  return f == PLOT_PNG ? "png" : f == PLOT_PDF ? "pdf" : "svg";
}

static cairo_status_t collect(void *closure, const unsigned char *data, unsigned int length)
{
  plot_doc *d = closure;
  if (d->len + length > d->cap) {
    size_t cap = d->cap ? d->cap : 65536;
    while (cap < d->len + length) cap *= 2;
    unsigned char *n = realloc(d->buf, cap);
    if (!n) {
      d->oom = 1;
      return CAIRO_STATUS_NO_MEMORY;
    }
    d->buf = n;
    d->cap = cap;
  }
  memcpy(d->buf + d->len, data, length);
  d->len += length;
  return CAIRO_STATUS_SUCCESS;
}

int plot_ready(void) { return plot_cairo_load(); }

plot_doc *plot_doc_open(const char *path, plot_format fmt, double w, double h)
{
  /* before the file is opened: without cairo nothing is written */
  if (plot_cairo_load()) return NULL;
  plot_doc *d = calloc(1, sizeof *d);
  if (!d) {
    cli_error("out of memory");
    return NULL;
  }
  d->fmt = fmt;
  d->w = w;
  d->h = h;
  if (cli_file_open(&d->cf, path)) {
    free(d);
    return NULL;
  }
  cli_record_output(path, d->output, sizeof d->output);
  if (fmt == PLOT_SVG) {
    d->surf = cairo_svg_surface_create_for_stream(collect, d, w, h);
  } else if (fmt == PLOT_PDF) {
    d->surf = cairo_pdf_surface_create_for_stream(collect, d, w, h);
  } else {
    d->surf = cairo_image_surface_create(CAIRO_FORMAT_ARGB32, (int)ceil(w * PNG_SCALE),
                                         (int)ceil(h * PNG_SCALE));
  }
  if (cairo_surface_status(d->surf) != CAIRO_STATUS_SUCCESS) {
    cli_error("%s: cannot create the %s surface: %s", path, plot_format_ext(fmt),
              cairo_status_to_string(cairo_surface_status(d->surf)));
    cairo_surface_destroy(d->surf);
    cli_file_abort(&d->cf);
    free(d);
    return NULL;
  }
  d->cr = cairo_create(d->surf);
  if (fmt == PLOT_PNG) cairo_scale(d->cr, PNG_SCALE, PNG_SCALE);
  /* white page */
  cairo_set_source_rgb(d->cr, 1, 1, 1);
  cairo_paint(d->cr);
  cairo_select_font_face(d->cr, FONT, CAIRO_FONT_SLANT_NORMAL, CAIRO_FONT_WEIGHT_NORMAL);
  return d;
}

cairo_t *plot_doc_cairo(plot_doc *d) { return d->cr; }

void plot_doc_title(plot_doc *d, const char *title)
{
  snprintf(d->title, sizeof d->title, "%s", title);
}

void plot_doc_output(plot_doc *d, const char *name) { snprintf(d->output, sizeof d->output, "%s", name); }

void plot_doc_words(plot_doc *d, const char *text)
{
  size_t n = strlen(text);
  if (d->nwords + n + 3 > d->capwords) {
    size_t cap = d->capwords ? d->capwords : 256;
    while (cap < d->nwords + n + 3) cap *= 2;
    char *w = realloc(d->words, cap);
    if (!w) return;
    d->words = w;
    d->capwords = cap;
  }
  if (d->nwords) {
    memcpy(d->words + d->nwords, "; ", 2);
    d->nwords += 2;
  }
  memcpy(d->words + d->nwords, text, n);
  d->nwords += n;
  d->words[d->nwords] = '\0';
}

static void xml_text(FILE *f, const char *s)
{
  for (; s && *s; s++) {
    if (*s == '<') fputs("&lt;", f);
    else if (*s == '>') fputs("&gt;", f);
    else if (*s == '&') fputs("&amp;", f);
    else fputc(*s, f);
  }
}

/* CRC-32 of PNG chunks (ISO 3309, as zlib's crc32) */
static uint32_t png_crc(uint32_t c, const unsigned char *p, size_t n)
{
  c = ~c;
  for (size_t i = 0; i < n; i++) {
    c ^= p[i];
    for (int k = 0; k < 8; k++) c = c & 1 ? 0xedb88320u ^ (c >> 1) : c >> 1;
  }
  return ~c;
}

static void be32(unsigned char *b, uint32_t x)
{
  b[0] = (unsigned char)(x >> 24);
  b[1] = (unsigned char)(x >> 16);
  b[2] = (unsigned char)(x >> 8);
  b[3] = (unsigned char)x;
}

/* a tEXt chunk KEYWORD\0TEXT */
static void png_text(FILE *f, const char *keyword, const char *text)
{
  size_t kl = strlen(keyword), tl = strlen(text);
  unsigned char hd[8], crc[4];
  be32(hd, (uint32_t)(kl + 1 + tl));
  memcpy(hd + 4, "tEXt", 4);
  uint32_t c = png_crc(0, hd + 4, 4);
  c = png_crc(c, (const unsigned char *)keyword, kl + 1);
  c = png_crc(c, (const unsigned char *)text, tl);
  be32(crc, c);
  fwrite(hd, 1, 8, f);
  fwrite(keyword, 1, kl + 1, f);
  fwrite(text, 1, tl, f);
  fwrite(crc, 1, 4, f);
}

int plot_doc_close(plot_doc *d, int commit)
{
  const cli_record *rec = cli_record_current();
  char *rtext = commit && rec ? cli_record_text(rec, d->output) : NULL;
  int rc = 0;
  if (!d) return -1;
  if (commit && d->fmt == PLOT_PDF) {
    cairo_pdf_surface_set_metadata(d->surf, CAIRO_PDF_METADATA_TITLE, d->title);
    cairo_pdf_surface_set_metadata(d->surf, CAIRO_PDF_METADATA_CREATOR, "mbd-run (libmbd)");
    if (d->words) cairo_pdf_surface_set_metadata(d->surf, CAIRO_PDF_METADATA_KEYWORDS, d->words);
    /* the run's record as the subject; the creation date is the record's
     * time (SOURCE_DATE_EPOCH when set: the same run gives the same bytes) */
    if (rtext) {
      cairo_pdf_surface_set_metadata(d->surf, CAIRO_PDF_METADATA_SUBJECT, rtext);
      const char *t = cli_record_get(rec, "time");
      if (t) cairo_pdf_surface_set_metadata(d->surf, CAIRO_PDF_METADATA_CREATE_DATE, t);
    }
  }
  cairo_destroy(d->cr);
  cairo_status_t st = cairo_surface_status(d->surf);
  if (commit && d->fmt == PLOT_PNG && st == CAIRO_STATUS_SUCCESS)
    st = cairo_surface_write_to_png_stream(d->surf, collect, d);   /* the record goes in after IHDR */
  cairo_surface_finish(d->surf);
  if (commit) {
    if (st == CAIRO_STATUS_SUCCESS) st = cairo_surface_status(d->surf);
    if (st != CAIRO_STATUS_SUCCESS || d->oom) {
      cli_error("%s: cannot draw: %s", d->cf.path, d->oom ? "out of memory" : cairo_status_to_string(st));
      rc = -1;
    } else if (d->fmt == PLOT_SVG) {
      /* the title and the words of the labels as text, right after the
       * root element's start tag */
      const char *b = (const char *)d->buf, *root = NULL, *gt = NULL;
      for (size_t i = 0; i + 4 < d->len; i++)
        if (memcmp(b + i, "<svg", 4) == 0) {
          root = b + i;
          break;
        }
      if (root) gt = memchr(root, '>', d->len - (size_t)(root - b));
      if (!gt) {
        fwrite(d->buf, 1, d->len, d->cf.f);
      } else {
        size_t head = (size_t)(gt + 1 - b);
        fwrite(d->buf, 1, head, d->cf.f);
        fputs("\n<title>", d->cf.f);
        xml_text(d->cf.f, d->title);
        fputs("</title>\n<desc>", d->cf.f);
        xml_text(d->cf.f, d->words);
        fputs("</desc>", d->cf.f);
        if (rtext) {
          fputs("\n<metadata id=\"mbd-run-record\">\n", d->cf.f);
          xml_text(d->cf.f, rtext);
          fputs("</metadata>", d->cf.f);
        }
        fwrite(d->buf + head, 1, d->len - head, d->cf.f);
      }
    } else if (d->fmt == PLOT_PDF) {
      fwrite(d->buf, 1, d->len, d->cf.f);
    } else if (d->len < 33 || memcmp(d->buf + 12, "IHDR", 4) != 0) {
      fwrite(d->buf, 1, d->len, d->cf.f);
    } else {   /* PNG: signature and IHDR (33 bytes), the record, the rest */
      fwrite(d->buf, 1, 33, d->cf.f);
      if (rtext) png_text(d->cf.f, "mbd-run-record", rtext);
      fwrite(d->buf + 33, 1, d->len - 33, d->cf.f);
    }
  }
  cairo_surface_destroy(d->surf);
  if (commit && rc == 0) rc = cli_file_commit(&d->cf);
  else cli_file_abort(&d->cf);
  free(d->buf);
  free(d->words);
  free(d);
  free(rtext);
  return rc;
}

/* ---- styles ---- */

static const double palette[][3] = {
    {0.122, 0.467, 0.706}, {0.839, 0.153, 0.157}, {0.173, 0.627, 0.173}, {1.000, 0.498, 0.055},
    {0.580, 0.404, 0.741}, {0.549, 0.337, 0.294}, {0.890, 0.467, 0.761}, {0.498, 0.498, 0.498},
    {0.737, 0.741, 0.133}, {0.090, 0.745, 0.812},
};

plot_style plot_style_color(int i)
{
  plot_style s;
  int k = ((i % 10) + 10) % 10;
  s.r = palette[k][0];
  s.g = palette[k][1];
  s.b = palette[k][2];
  s.width = 1.4;
  s.dash = PLOT_SOLID;
  s.marker = PLOT_MARK_NONE;
  s.marker_size = 4.0;
  return s;
}

plot_style plot_style_dashed(int i)
{
  plot_style s = plot_style_color(i);
  s.dash = PLOT_DASHED;
  return s;
}

static void apply_style(cairo_t *cr, plot_style s)
{
  static const double dashed[] = {5.0, 3.0}, dotted[] = {1.0, 2.5};
  cairo_set_source_rgb(cr, s.r, s.g, s.b);
  cairo_set_line_width(cr, s.width > 0 ? s.width : 1.0);
  if (s.dash == PLOT_DASHED) cairo_set_dash(cr, dashed, 2, 0);
  else if (s.dash == PLOT_DOTTED) cairo_set_dash(cr, dotted, 2, 0);
  else cairo_set_dash(cr, NULL, 0, 0);
  cairo_set_line_cap(cr, s.dash == PLOT_DOTTED ? CAIRO_LINE_CAP_ROUND : CAIRO_LINE_CAP_BUTT);
  cairo_set_line_join(cr, CAIRO_LINE_JOIN_ROUND);
}

static void marker(cairo_t *cr, double x, double y, plot_style s)
{
  double r = s.marker_size;
  cairo_set_dash(cr, NULL, 0, 0);
  if (s.marker == PLOT_MARK_CIRCLE) {
    cairo_new_sub_path(cr);
    cairo_arc(cr, x, y, r, 0, 2 * M_PI);
    cairo_fill(cr);
  } else if (s.marker == PLOT_MARK_CROSS) {
    cairo_set_line_width(cr, 1.6);
    cairo_move_to(cr, x - r, y - r);
    cairo_line_to(cr, x + r, y + r);
    cairo_move_to(cr, x - r, y + r);
    cairo_line_to(cr, x + r, y - r);
    cairo_stroke(cr);
  } else if (s.marker == PLOT_MARK_SQUARE) {
    cairo_rectangle(cr, x - r, y - r, 2 * r, 2 * r);
    cairo_fill(cr);
  }
}

/* ---- text ---- */

enum { AL_LEFT = 0, AL_CENTER = 1, AL_RIGHT = 2 };

static void text(cairo_t *cr, double x, double y, double size, int halign, int valign_mid,
                 double angle, const char *s)
{
  cairo_text_extents_t e;
  cairo_save(cr);
  cairo_set_font_size(cr, size);
  cairo_text_extents(cr, s, &e);
  cairo_translate(cr, x, y);
  if (angle != 0) cairo_rotate(cr, angle);
  double dx = halign == AL_CENTER ? -e.x_advance / 2 : halign == AL_RIGHT ? -e.x_advance : 0;
  double dy = valign_mid ? size * 0.36 : 0;
  cairo_move_to(cr, dx, dy);
  cairo_show_text(cr, s);
  cairo_restore(cr);
}

static double text_width(cairo_t *cr, double size, const char *s)
{
  cairo_text_extents_t e;
  cairo_save(cr);
  cairo_set_font_size(cr, size);
  cairo_text_extents(cr, s, &e);
  cairo_restore(cr);
  return e.x_advance;
}

/* ---- axes ---- */

void plot_axes_init(plot_axes *a, plot_doc *d, double x, double y, double w, double h,
                    const char *title, const char *xlabel, const char *ylabel)
{
  memset(a, 0, sizeof *a);
  a->doc = d;
  a->cr = d->cr;
  a->bx = x;
  a->by = y;
  a->bw = w;
  a->bh = h;
  snprintf(a->title, sizeof a->title, "%s", title ? title : "");
  snprintf(a->xlabel, sizeof a->xlabel, "%s", xlabel ? xlabel : "");
  snprintf(a->ylabel, sizeof a->ylabel, "%s", ylabel ? ylabel : "");
  a->xmin = a->ymin = INFINITY;
  a->xmax = a->ymax = -INFINITY;
}

void plot_axes_extend_xy(plot_axes *a, double x, double y)
{
  if (isfinite(x)) {
    if (x < a->xmin) a->xmin = x;
    if (x > a->xmax) a->xmax = x;
    a->have_x = 1;
  }
  if (isfinite(y)) {
    if (y < a->ymin) a->ymin = y;
    if (y > a->ymax) a->ymax = y;
    a->have_y = 1;
  }
}

void plot_axes_extend(plot_axes *a, const double *x, int xs, const double *y, int ys, int n)
{
  for (int i = 0; i < n; i++) {
    double xv = x[(size_t)i * (size_t)xs], yv = y[(size_t)i * (size_t)ys];
    if (isfinite(xv) && isfinite(yv)) plot_axes_extend_xy(a, xv, yv);
  }
}

void plot_axes_set_x(plot_axes *a, double lo, double hi)
{
  a->xmin = lo;
  a->xmax = hi;
  a->have_x = a->fixed_x = 1;
}

void plot_axes_set_y(plot_axes *a, double lo, double hi)
{
  a->ymin = lo;
  a->ymax = hi;
  a->have_y = a->fixed_y = 1;
}

/* a 1-2-5 step giving about `target` intervals over span */
static double nice_step(double span, int target)
{
  double raw = span / target, p = pow(10.0, floor(log10(raw))), f = raw / p;
  double s = f < 1.5 ? 1 : f < 3.5 ? 2 : f < 7.5 ? 5 : 10;
  return s * p;
}

static void nice_range(double *lo, double *hi, double *step, int fixed, int target)
{
  if (!(*hi > *lo)) {
    double c = isfinite(*lo) ? *lo : 0.0, h = fabs(c) > 1e-300 ? 0.1 * fabs(c) : 1.0;
    *lo = c - h;
    *hi = c + h;
  }
  /* a range tiny against its values (a conserved energy): widen to show it flat */
  double mag = fmax(fabs(*lo), fabs(*hi));
  if (*hi - *lo < 1e-9 * mag) {
    double c = 0.5 * (*lo + *hi), h = 1e-3 * mag;
    *lo = c - h;
    *hi = c + h;
  }
  *step = nice_step(*hi - *lo, target);
  if (!fixed) {
    *lo = floor(*lo / *step + 1e-9) * *step;
    *hi = ceil(*hi / *step - 1e-9) * *step;
  }
}

static void tick_label(char *buf, size_t size, double v, double step)
{
  int dec = (int)fmax(0.0, -floor(log10(step) + 1e-9));
  if (fabs(v) < step * 1e-6) v = 0.0;
  char tmp[40];
  snprintf(tmp, sizeof tmp, "%.*f", dec, v);
  if (tmp[0] == '-') snprintf(buf, size, "\xe2\x88\x92%s", tmp + 1);   /* U+2212 minus */
  else snprintf(buf, size, "%s", tmp);
}

static double X(const plot_axes *a, double x) { return a->px + (x - a->xmin) / (a->xmax - a->xmin) * a->pw; }
static double Y(const plot_axes *a, double y)
{
  double f = (y - a->ymin) / (a->ymax - a->ymin) * a->ph;
  return a->flip_y ? a->py + f : a->py + a->ph - f;
}

void plot_axes_begin(plot_axes *a)
{
  cairo_t *cr = a->cr;
  const double fs = 10.0;
  if (!a->have_x) a->xmin = 0, a->xmax = 1;
  if (!a->have_y) a->ymin = 0, a->ymax = 1;
  /* the plotting area: room for the title, tick labels and axis labels */
  a->px = a->bx + 62;
  a->py = a->by + (a->title[0] ? 26 : 10);
  a->pw = a->bw - 62 - 14;
  a->ph = a->by + a->bh - 40 - a->py;
  nice_range(&a->xmin, &a->xmax, &a->xstep, a->fixed_x, (int)fmax(3, a->pw / 70));
  nice_range(&a->ymin, &a->ymax, &a->ystep, a->fixed_y, (int)fmax(3, a->ph / 45));
  if (a->log_y && a->ystep < 1.0) {   /* whole decades */
    a->ystep = 1.0;
    if (!a->fixed_y) {
      a->ymin = floor(a->ymin + 1e-9);
      a->ymax = ceil(a->ymax - 1e-9);
      if (a->ymax <= a->ymin) a->ymax = a->ymin + 1.0;
    }
  }
  if (a->equal) {
    double sx = (a->xmax - a->xmin) / a->pw, sy = (a->ymax - a->ymin) / a->ph;
    if (sx > sy) {
      double c = 0.5 * (a->ymin + a->ymax), h = 0.5 * sx * a->ph;
      a->ymin = c - h, a->ymax = c + h;
      a->ystep = a->xstep;
    } else {
      double c = 0.5 * (a->xmin + a->xmax), h = 0.5 * sy * a->pw;
      a->xmin = c - h, a->xmax = c + h;
      a->xstep = a->ystep;
    }
  }
  cairo_save(cr);
  /* grid and ticks */
  cairo_set_line_width(cr, 0.5);
  cairo_set_dash(cr, NULL, 0, 0);
  char lab[64];
  for (int pass = 0; pass < 2; pass++) {
    double lo = pass ? a->ymin : a->xmin, hi = pass ? a->ymax : a->xmax, st = pass ? a->ystep : a->xstep;
    for (double v = ceil(lo / st - 1e-9) * st; v <= hi + 1e-9 * st; v += st) {
      double vv = fabs(v) < 1e-9 * st ? 0.0 : v;
      cairo_set_source_rgb(cr, 0.88, 0.88, 0.88);
      if (pass == 0) {
        double x = X(a, vv);
        cairo_move_to(cr, x, a->py);
        cairo_line_to(cr, x, a->py + a->ph);
        cairo_stroke(cr);
        cairo_set_source_rgb(cr, 0, 0, 0);
        cairo_move_to(cr, x, a->py + a->ph);
        cairo_line_to(cr, x, a->py + a->ph + 4);
        cairo_stroke(cr);
        tick_label(lab, sizeof lab, vv, st);
        text(cr, x, a->py + a->ph + 15, fs, AL_CENTER, 0, 0, lab);
      } else {
        double y = Y(a, vv);
        cairo_move_to(cr, a->px, y);
        cairo_line_to(cr, a->px + a->pw, y);
        cairo_stroke(cr);
        cairo_set_source_rgb(cr, 0, 0, 0);
        cairo_move_to(cr, a->px - 4, y);
        cairo_line_to(cr, a->px, y);
        cairo_stroke(cr);
        if (a->log_y) snprintf(lab, sizeof lab, "%g", pow(10.0, vv));
        else tick_label(lab, sizeof lab, vv, st);
        text(cr, a->px - 6, y, fs, AL_RIGHT, 1, 0, lab);
      }
    }
  }
  /* frame, labels, title */
  cairo_set_source_rgb(cr, 0, 0, 0);
  cairo_set_line_width(cr, 0.9);
  cairo_rectangle(cr, a->px, a->py, a->pw, a->ph);
  cairo_stroke(cr);
  if (a->xlabel[0]) text(cr, a->px + a->pw / 2, a->py + a->ph + 31, 11, AL_CENTER, 0, 0, a->xlabel);
  if (a->ylabel[0]) text(cr, a->bx + 14, a->py + a->ph / 2, 11, AL_CENTER, 0, -M_PI / 2, a->ylabel);
  if (a->title[0]) {
    cairo_select_font_face(cr, FONT, CAIRO_FONT_SLANT_NORMAL, CAIRO_FONT_WEIGHT_BOLD);
    text(cr, a->px + a->pw / 2, a->by + 17, 12, AL_CENTER, 0, 0, a->title);
    cairo_select_font_face(cr, FONT, CAIRO_FONT_SLANT_NORMAL, CAIRO_FONT_WEIGHT_NORMAL);
  }
  cairo_restore(cr);
  char words[400];
  snprintf(words, sizeof words, "%s%sx: %s; y: %s", a->title, a->title[0] ? "; " : "", a->xlabel, a->ylabel);
  plot_doc_words(a->doc, words);
  /* everything from here is clipped to the plotting area */
  cairo_save(cr);
  cairo_rectangle(cr, a->px, a->py, a->pw, a->ph);
  cairo_clip(cr);
}

void plot_legend_add(plot_axes *a, plot_style s, const char *label)
{
  if (!label || a->nleg >= PLOT_MAX_LEGEND) return;
  for (int i = 0; i < a->nleg; i++)
    if (strcmp(a->leg_label[i], label) == 0) return;
  snprintf(a->leg_label[a->nleg], sizeof a->leg_label[0], "%s", label);
  a->leg_style[a->nleg++] = s;
}

void plot_line(plot_axes *a, const double *x, int xs, const double *y, int ys, int n, plot_style s,
               const char *label)
{
  cairo_t *cr = a->cr;
  apply_style(cr, s);
  if (s.width > 0) {
    int pen = 0;
    cairo_new_path(cr);
    for (int i = 0; i < n; i++) {
      double xv = x[(size_t)i * (size_t)xs], yv = y[(size_t)i * (size_t)ys];
      if (!isfinite(xv) || !isfinite(yv)) {
        pen = 0;
        continue;
      }
      if (pen) cairo_line_to(cr, X(a, xv), Y(a, yv));
      else cairo_move_to(cr, X(a, xv), Y(a, yv));
      pen = 1;
    }
    cairo_stroke(cr);
  }
  if (s.marker)
    for (int i = 0; i < n; i++) {
      double xv = x[(size_t)i * (size_t)xs], yv = y[(size_t)i * (size_t)ys];
      if (isfinite(xv) && isfinite(yv)) marker(cr, X(a, xv), Y(a, yv), s);
    }
  plot_legend_add(a, s, label);
}

void plot_vline(plot_axes *a, double x, plot_style s, const char *label)
{
  double xs[2] = {x, x}, ys[2] = {a->ymin, a->ymax};
  s.marker = 0;
  plot_line(a, xs, 1, ys, 1, 2, s, label);
}

void plot_hline(plot_axes *a, double y, plot_style s, const char *label)
{
  double xs[2] = {a->xmin, a->xmax}, ys[2] = {y, y};
  s.marker = 0;
  plot_line(a, xs, 1, ys, 1, 2, s, label);
}

void plot_circle(plot_axes *a, double cx, double cy, double r, plot_style s, const char *label)
{
  enum { N = 181 };
  double xs[N], ys[N];
  for (int i = 0; i < N; i++) {
    xs[i] = cx + r * cos(2 * M_PI * i / (N - 1));
    ys[i] = cy + r * sin(2 * M_PI * i / (N - 1));
  }
  s.marker = 0;
  plot_line(a, xs, 1, ys, 1, N, s, label);
}

void plot_rect(plot_axes *a, double x0, double y0, double x1, double y1, plot_style s,
               const char *label)
{
  cairo_t *cr = a->cr;
  double u0 = X(a, x0), u1 = X(a, x1), w0 = Y(a, y0), w1 = Y(a, y1);
  cairo_save(cr);
  cairo_set_antialias(cr, CAIRO_ANTIALIAS_NONE);   /* no seams between neighbours */
  cairo_set_source_rgb(cr, s.r, s.g, s.b);
  cairo_rectangle(cr, fmin(u0, u1), fmin(w0, w1), fabs(u1 - u0), fabs(w1 - w0));
  cairo_fill(cr);
  cairo_restore(cr);
  s.width = 0;
  s.marker = PLOT_MARK_SQUARE;
  s.marker_size = 4.5;
  plot_legend_add(a, s, label);
}

void plot_axes_end(plot_axes *a)
{
  cairo_t *cr = a->cr;
  cairo_restore(cr);   /* the clip of plot_axes_begin */
  if (a->nleg == 0) return;
  const double fs = 9.5, lh = 13, sw = 22;
  double wmax = 0;
  for (int i = 0; i < a->nleg; i++) wmax = fmax(wmax, text_width(cr, fs, a->leg_label[i]));
  double bw = sw + 10 + wmax + 8, bh = a->nleg * lh + 6;
  double x0 = a->px + a->pw - bw - 6, y0 = a->py + 6;
  cairo_save(cr);
  cairo_set_dash(cr, NULL, 0, 0);
  cairo_set_source_rgba(cr, 1, 1, 1, 0.85);
  cairo_rectangle(cr, x0, y0, bw, bh);
  cairo_fill_preserve(cr);
  cairo_set_source_rgb(cr, 0.6, 0.6, 0.6);
  cairo_set_line_width(cr, 0.5);
  cairo_stroke(cr);
  char words[1600] = "legend:";
  for (int i = 0; i < a->nleg; i++) {
    plot_style s = a->leg_style[i];
    double y = y0 + 3 + lh * (i + 0.5);
    apply_style(cr, s);
    if (s.width > 0) {
      cairo_move_to(cr, x0 + 5, y);
      cairo_line_to(cr, x0 + 5 + sw, y);
      cairo_stroke(cr);
    }
    if (s.marker) marker(cr, x0 + 5 + sw / 2, y, s);
    cairo_set_source_rgb(cr, 0, 0, 0);
    text(cr, x0 + sw + 10, y, fs, AL_LEFT, 1, 0, a->leg_label[i]);
    size_t l = strlen(words);
    snprintf(words + l, sizeof words - l, " %s%s", a->leg_label[i], i + 1 < a->nleg ? "," : "");
  }
  cairo_restore(cr);
  plot_doc_words(a->doc, words);
}

/* ---- the eigenvalue plot ---- */

int plot_eigenvalues(const char *path, const mbd_model *m, int n, const double *re, const double *im,
                     double max_abs, int stable)
{
  plot_format fmt;
  if (plot_format_from_path(path, &fmt)) {
    cli_error("--plot %s: the file name must end in .svg, .png or .pdf", path);
    return -1;
  }
  plot_doc *doc = plot_doc_open(path, fmt, 460, 460);
  if (!doc) return -1;
  char title[200];
  snprintf(title, sizeof title, "%s: eigenvalues of the step map", m->name);
  plot_doc_title(doc, title);
  plot_axes a;
  char sub[200];
  snprintf(sub, sizeof sub, "%s: max |\xce\xbb| = %.4f, %s", m->name, max_abs,
           stable < 0 ? "not a fixed point (no verdict)" : stable ? "stable" : "unstable");
  plot_axes_init(&a, doc, 0, 0, 460, 460, sub, "Re \xce\xbb", "Im \xce\xbb");
  a.equal = 1;
  plot_axes_extend_xy(&a, -1.15, -1.15);
  plot_axes_extend_xy(&a, 1.15, 1.15);
  for (int i = 0; i < n; i++) plot_axes_extend_xy(&a, re[i] * 1.1, im[i] * 1.1);
  plot_axes_begin(&a);
  plot_style axis = plot_style_color(7);
  axis.width = 0.7;
  plot_hline(&a, 0, axis, NULL);
  plot_vline(&a, 0, axis, NULL);
  plot_style uc = plot_style_dashed(7);
  uc.r = uc.g = uc.b = 0.2;
  plot_circle(&a, 0, 0, 1, uc, "unit circle |\xce\xbb| = 1");
  plot_style ms = plot_style_color(stable > 0 ? 0 : 1);
  ms.width = 0;
  ms.marker = PLOT_MARK_CROSS;
  ms.marker_size = 5;
  plot_line(&a, re, 1, im, 1, n, ms, "eigenvalues");
  char lab[64];
  cairo_t *cr = plot_doc_cairo(doc);
  for (int i = 0; i < n; i++) {
    if (im[i] < 0 && n > 1) continue;
    snprintf(lab, sizeof lab, im[i] != 0 ? "%.3f \xc2\xb1 %.3fi" : "%.3f", re[i], fabs(im[i]));
    cairo_set_source_rgb(cr, 0, 0, 0);
    text(cr, X(&a, re[i]) + 7, Y(&a, im[i]) - 7, 9.5, AL_LEFT, 0, 0, lab);
  }
  plot_axes_end(&a);
  return plot_doc_close(doc, 1);
}
