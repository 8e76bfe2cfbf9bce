/* mbd-run/cmd_rerun.c — `mbd-run rerun FILE [--model PATH] [-o OUT]`: run
 * again the command recorded in an output file (record.h) and say whether
 * the new result equals the old one.
 *
 * The record is read from the file whatever its format (CSV, JSON, SVG,
 * PNG, PDF, HTML) and its checksum checked: an edited record is reported and
 * nothing is run.  The model file (the recorded path, or --model PATH) must
 * have the recorded SHA-256.  The command then runs as a child process in a
 * new temporary directory: the model argument is the checked file, the
 * values of --out and --plot are their base names there (nothing outside is
 * written), --resume is dropped, the recorded back end is asked for
 * (--codegen off for codegen=interpreter, on for cc when this build has a
 * compiler), the recorded equations (--reduce on for a record with
 * equations=reduced, else off), and the child is given the original's time
 * (SOURCE_DATE_EPOCH), command and model file to record
 * (MBD_RUN_REPLAY_COMMAND, MBD_RUN_REPLAY_MODEL_FILE), so that an unchanged
 * computation writes the same bytes.  The file the record names (output) is
 * compared with the old one: bit for bit; else, the records aside, bit for
 * bit; else the largest numeric difference (text formats) or pixel
 * difference (PNG).  Exit 0 when the result is reproduced, 4 when it
 * differs, 1 on an error (no record, an edited record, the model's hash,
 * the child writing nothing), 2 on bad usage.  -o OUT keeps the new file. */
#define _DEFAULT_SOURCE   /* mkdtemp, timegm, realpath */
#include <dirent.h>
#include <errno.h>
#include <fcntl.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>

#include "mbd-run/cairo_dl.h"
#include "mbd-run/cli.h"
#include "mbd-run/plot.h"
#include "mbd-run/record.h"

#include "libmbd/tape/codegen.h"

typedef enum { F_CSV, F_JSON, F_SVG, F_HTML, F_PNG, F_PDF } fkind;
static const char *const kind_name[] = {"CSV", "JSON", "SVG", "HTML", "PNG", "PDF"};

typedef struct buf {
  char *p;
  size_t n;
} buf;

static int read_all(const char *path, buf *b)
{
  FILE *f = fopen(path, "rb");
  size_t cap = 0;
  b->p = NULL;
  b->n = 0;
  if (!f) return -1;
  for (;;) {
    if (b->n + 1 >= cap) {
      size_t c2 = cap ? 2 * cap : 65536;
      char *q = realloc(b->p, c2);
      if (!q) {
        fclose(f);
        free(b->p);
        errno = ENOMEM;
        return -1;
      }
      b->p = q;
      cap = c2;
    }
    size_t got = fread(b->p + b->n, 1, cap - b->n - 1, f);
    b->n += got;
    if (got == 0) break;
  }
  int bad = ferror(f);
  fclose(f);
  b->p[b->n] = '\0';
  if (bad) {
    free(b->p);
    b->p = NULL;
    errno = EIO;
    return -1;
  }
  return 0;
}

/* ---- text collected into a growing string ---- */

typedef struct str {
  char *p;
  size_t n, cap;
  int oom;
} str;

static void str_add(str *s, const char *t, size_t n)
{
  if (s->oom) return;
  if (s->n + n + 1 > s->cap) {
    size_t c = s->cap ? s->cap : 1024;
    while (c < s->n + n + 1) c *= 2;
    char *q = realloc(s->p, c);
    if (!q) {
      s->oom = 1;
      return;
    }
    s->p = q;
    s->cap = c;
  }
  memcpy(s->p + s->n, t, n);
  s->n += n;
  s->p[s->n] = '\0';
}

static void str_utf8(str *s, unsigned long c)
{
  char u[4];
  if (c < 0x80) u[0] = (char)c, str_add(s, u, 1);
  else if (c < 0x800) {
    u[0] = (char)(0xc0 | (c >> 6));
    u[1] = (char)(0x80 | (c & 0x3f));
    str_add(s, u, 2);
  } else {
    u[0] = (char)(0xe0 | (c >> 12));
    u[1] = (char)(0x80 | ((c >> 6) & 0x3f));
    u[2] = (char)(0x80 | (c & 0x3f));
    str_add(s, u, 3);
  }
}

/* ---- finding the record and the span it takes in the file ---- */

/* a JSON string at p (after its opening quote) into s; the position after
 * the closing quote, NULL if malformed */
static const char *json_string(const char *p, const char *end, str *s)
{
  while (p < end && *p != '"') {
    if (*p == '\\') {
      if (++p >= end) return NULL;
      char c = *p++;
      if (c == 'u') {
        if (end - p < 4) return NULL;
        char h[5] = {p[0], p[1], p[2], p[3], 0}, *e;
        unsigned long u = strtoul(h, &e, 16);
        if (*e) return NULL;
        str_utf8(s, u);
        p += 4;
      } else {
        const char *from = "\"\\/bfnrt", *to = "\"\\/\b\f\n\r\t";
        const char *k = strchr(from, c);
        if (!k || !c) return NULL;
        str_add(s, to + (k - from), 1);
      }
    } else {
      str_add(s, p, 1);
      p++;
    }
  }
  return p < end ? p + 1 : NULL;
}

static const char *skip_ws(const char *p, const char *end)
{
  while (p < end && (*p == ' ' || *p == '\n' || *p == '\r' || *p == '\t')) p++;
  return p;
}

/* "provenance": {"record": "...", "key": "value", ...} at p (the '{'):
 * the record's text lines into t; the position after the '}' */
static const char *json_record(const char *p, const char *end, str *t)
{
  int first = 1;
  p = skip_ws(p, end);
  if (p >= end || *p != '{') return NULL;
  p = skip_ws(p + 1, end);
  while (p < end && *p != '}') {
    str k = {0}, v = {0};
    if (*p != '"' || !(p = json_string(p + 1, end, &k))) goto bad;
    p = skip_ws(p, end);
    if (p >= end || *p != ':') goto bad;
    p = skip_ws(p + 1, end);
    if (p >= end || *p != '"' || !(p = json_string(p + 1, end, &v))) goto bad;
    str_add(t, "# ", 2);
    if (first) {
      if (!k.p || strcmp(k.p, "record") != 0) goto bad;
    } else {
      str_add(t, k.p ? k.p : "", k.n);
      str_add(t, "=", 1);
    }
    str_add(t, v.p ? v.p : "", v.n);
    str_add(t, "\n", 1);
    first = 0;
    free(k.p);
    free(v.p);
    p = skip_ws(p, end);
    if (p < end && *p == ',') p = skip_ws(p + 1, end);
    continue;
  bad:
    free(k.p);
    free(v.p);
    return NULL;
  }
  return p < end ? p + 1 : NULL;
}

static const char *find(const char *hay, size_t n, const char *needle)
{
  size_t k = strlen(needle);
  for (size_t i = 0; i + k <= n; i++)
    if (hay[i] == needle[0] && memcmp(hay + i, needle, k) == 0) return hay + i;
  return NULL;
}

static unsigned long be32(const unsigned char *b)
{
  return (unsigned long)b[0] << 24 | (unsigned long)b[1] << 16 | (unsigned long)b[2] << 8 | b[3];
}

/* The record's text (lines "# ...") into t and the bytes it takes in the
 * file ([*a, *b): stripped for the comparison; *a == *b when it cannot be
 * stripped, PDF).  0, or -1 when the file has no record. */
static int extract(const buf *f, fkind *kind, str *t, size_t *a, size_t *b)
{
  const char *p = f->p, *end = f->p + f->n;
  *a = *b = 0;
  if (f->n >= 8 && memcmp(p, "\x89PNG\r\n\x1a\n", 8) == 0) {
    *kind = F_PNG;
    for (size_t i = 8; i + 12 <= f->n;) {
      unsigned long len = be32((const unsigned char *)p + i);
      if (len > f->n - i - 12) break;
      if (memcmp(p + i + 4, "tEXt", 4) == 0 && len > 15 && memcmp(p + i + 8, "mbd-run-record", 15) == 0) {
        str_add(t, p + i + 8 + 15, len - 15);
        *a = i;
        *b = i + 12 + len;
        return 0;
      }
      i += 12 + len;
    }
    return -1;
  }
  if (f->n >= 5 && memcmp(p, "%PDF-", 5) == 0) {
    *kind = F_PDF;
    const char *s = find(p, f->n, "/Subject ");
    if (!s) return -1;
    s += 9;
    if (s < end && *s == '<') {   /* UTF-16BE in hex, after its byte order mark (BMP only) */
      int k = 0;
      for (s++; s + 4 <= end && *s != '>'; s += 4) {
        char h[5] = {s[0], s[1], s[2], s[3], 0}, *e;
        unsigned long c = strtoul(h, &e, 16);
        if (*e) return -1;
        if (k++ == 0 && c == 0xfeff) continue;
        str_utf8(t, c);
      }
    } else if (s < end && *s == '(') {   /* a literal string: \ escapes */
      for (s++; s < end && *s != ')'; s++) {
        if (*s == '\\' && s + 1 < end) {
          s++;
          char c = *s == 'n' ? '\n' : *s == 'r' ? '\r' : *s;
          str_add(t, &c, 1);
        } else str_add(t, s, 1);
      }
    } else return -1;
    return 0;
  }
  const char *m = find(p, f->n, "<metadata id=\"mbd-run-record\">");
  if (m) {
    *kind = F_SVG;
    const char *s = m + strlen("<metadata id=\"mbd-run-record\">"), *e = find(s, (size_t)(end - s), "</metadata>");
    if (!e) return -1;
    if (*s == '\n') s++;
    for (; s < e; s++) {
      if (*s == '&') {
        static const char *const ent[] = {"&lt;", "<", "&gt;", ">", "&amp;", "&"};
        int hit = 0;
        for (int k = 0; k < 6; k += 2)
          if ((size_t)(e - s) >= strlen(ent[k]) && memcmp(s, ent[k], strlen(ent[k])) == 0) {
            str_add(t, ent[k + 1], 1);
            s += strlen(ent[k]) - 1;
            hit = 1;
            break;
          }
        if (!hit) str_add(t, s, 1);
      } else str_add(t, s, 1);
    }
    *a = (size_t)(m - p);
    *b = (size_t)(e + strlen("</metadata>") - p);
    if (*a > 0 && p[*a - 1] == '\n') (*a)--;
    return 0;
  }
  const char *h = find(p, f->n, "<script type=\"application/json\" id=\"mbd-run-record\">{\"provenance\": ");
  if (h) {
    *kind = F_HTML;
    const char *s = h + strlen("<script type=\"application/json\" id=\"mbd-run-record\">{\"provenance\": ");
    const char *e = json_record(s, end, t);
    if (!e || !(e = find(e, (size_t)(end - e), "</script>\n"))) return -1;
    *a = (size_t)(h - p);
    *b = (size_t)(e + 10 - p);
    return 0;
  }
  const char *nl0 = memchr(p, '\n', f->n);
  size_t i0 = nl0 ? (size_t)(nl0 - p) + 1 : f->n;   /* a CSV: the column names, then the record */
  if (f->n >= i0 + 10 && memcmp(p + i0, "# mbd-run ", 10) == 0) {
    *kind = F_CSV;
    size_t i = i0;
    *a = i0;
    while (i < f->n && p[i] == '#') {
      const char *nl = memchr(p + i, '\n', f->n - i);
      size_t j = nl ? (size_t)(nl - p) + 1 : f->n;
      str_add(t, p + i, j - i);
      i = j;
    }
    *b = i;
    return 0;
  }
  if (f->n && p[0] == '{') {
    *kind = F_JSON;
    const char *s = find(p, f->n, "\"provenance\": ");
    if (!s) return -1;
    const char *e = json_record(s + 14, end, t);
    if (!e) return -1;
    if (e < end && *e == ',') e++;
    if (e < end && (*e == ' ' || *e == '\n')) e++;
    *a = (size_t)(s - p);
    *b = (size_t)(e - p);
    return 0;
  }
  return -1;
}

/* ---- the comparison ---- */

static int is_num_start(const char *s, const char *end)
{
  if (s < end && (*s == '-' || *s == '+')) s++;
  if (s < end && *s == '.') s++;
  return s < end && *s >= '0' && *s <= '9';
}

typedef struct diff {
  double max_abs, max_rel, old_v, new_v;
  long line, count;
  int structure;   /* the texts differ other than in numbers */
  long sline;
  const char *sold, *snew;   /* there (not terminated at the line's end) */
  size_t at, sat;            /* the offsets in the old text of the largest difference, of sold */
} diff;

/* the largest difference between the numbers of two texts that are the same
 * elsewhere */
static void text_diff(const char *a, size_t na, const char *b, size_t nb, diff *d)
{
  const char *p = a, *pe = a + na, *q = b, *qe = b + nb;
  long line = 1;
  memset(d, 0, sizeof *d);
  while (p < pe && q < qe) {
    int prev_ident = p > a && ((p[-1] >= 'a' && p[-1] <= 'z') || (p[-1] >= 'A' && p[-1] <= 'Z') || p[-1] == '_');
    if (!prev_ident && is_num_start(p, pe) && is_num_start(q, qe)) {
      char *e1, *e2;
      double x = strtod(p, &e1), y = strtod(q, &e2);
      if (e1 > p && e2 > q) {
        if (x != y && !(isnan(x) && isnan(y))) {
          double ad = fabs(x - y), rd = ad / fmax(fabs(x), fabs(y));
          d->count++;
          if (ad > d->max_abs || d->count == 1) {
            d->max_abs = ad;
            d->old_v = x;
            d->new_v = y;
            d->line = line;
            d->at = (size_t)(p - a);
          }
          if (rd > d->max_rel) d->max_rel = rd;
        }
        p = e1;
        q = e2;
        continue;
      }
    }
    if (*p != *q) {
      while (p > a && q > b && !strchr(",; \t\"'<>=:[]{}()", p[-1])) p--, q--;   /* from the word's start */
      d->sat = (size_t)(p - a);
      d->structure = 1;
      d->sline = line;
      d->sold = p;
      d->snew = q;
      return;
    }
    if (*p == '\n') line++;
    p++;
    q++;
  }
  if (p < pe || q < qe) {
    d->sat = (size_t)(p - a);
    d->structure = 1;
    d->sline = line;
    d->sold = p;
    d->snew = q;
  }
}

/* up to 60 bytes of s, to its line's end */
static int piece(const char *s)
{
  int n = 0;
  while (s && s[n] && s[n] != '\n' && n < 60) n++;
  return n;
}

typedef struct png_src {
  const unsigned char *p;
  size_t n, at;
} png_src;

static cairo_status_t png_read(void *closure, unsigned char *data, unsigned int length)
{
  png_src *s = closure;
  if (s->n - s->at < length) return CAIRO_STATUS_READ_ERROR;
  memcpy(data, s->p + s->at, length);
  s->at += length;
  return CAIRO_STATUS_SUCCESS;
}

/* the largest channel difference of two PNG pictures (0..255); -1 when
 * they cannot be read or their sizes differ */
static int png_diff(const buf *a, const buf *b, long *npix)
{
  png_src sa = {(const unsigned char *)a->p, a->n, 0}, sb = {(const unsigned char *)b->p, b->n, 0};
  int worst = -1;
  *npix = 0;
  if (plot_cairo_load()) return -1;
  cairo_surface_t *x = cairo_image_surface_create_from_png_stream(png_read, &sa);
  cairo_surface_t *y = cairo_image_surface_create_from_png_stream(png_read, &sb);
  if (cairo_surface_status(x) == CAIRO_STATUS_SUCCESS && cairo_surface_status(y) == CAIRO_STATUS_SUCCESS &&
      cairo_image_surface_get_width(x) == cairo_image_surface_get_width(y) &&
      cairo_image_surface_get_height(x) == cairo_image_surface_get_height(y)) {
    int w = cairo_image_surface_get_width(x), h = cairo_image_surface_get_height(x);
    int sx = cairo_image_surface_get_stride(x), sy = cairo_image_surface_get_stride(y);
    const unsigned char *dx = cairo_image_surface_get_data(x), *dy = cairo_image_surface_get_data(y);
    worst = 0;
    for (int j = 0; j < h; j++)
      for (int i = 0; i < w; i++) {
        int px = 0;
        for (int c = 0; c < 4; c++) {
          int dd = abs((int)dx[(size_t)j * sx + 4 * i + c] - (int)dy[(size_t)j * sy + 4 * i + c]);
          if (dd > worst) worst = dd;
          px |= dd;
        }
        *npix += px != 0;
      }
  }
  cairo_surface_destroy(x);
  cairo_surface_destroy(y);
  return worst;
}

/* ---- the command line ---- */

/* split the recorded command (words of a POSIX shell, as record.c quotes
 * them: plain or in single quotes, a quote as '\'') */
static int split_words(const char *s, char ***words, int *n)
{
  int cap = 16;
  char **w = malloc(sizeof *w * (size_t)cap);
  *n = 0;
  if (!w) return -1;
  while (*s) {
    while (*s == ' ') s++;
    if (!*s) break;
    str cur = {0};
    str_add(&cur, "", 0);
    while (*s && *s != ' ') {
      if (*s == '\'') {
        const char *e = strchr(s + 1, '\'');
        if (!e) goto bad;
        str_add(&cur, s + 1, (size_t)(e - s - 1));
        s = e + 1;
      } else if (*s == '\\' && s[1]) {
        str_add(&cur, s + 1, 1);
        s += 2;
      } else {
        str_add(&cur, s, 1);
        s++;
      }
    }
    if (cur.oom) goto bad;
    if (*n + 2 >= cap) {
      cap *= 2;
      char **w2 = realloc(w, sizeof *w * (size_t)cap);
      if (!w2) {
        free(cur.p);
        goto bad;
      }
      w = w2;
    }
    w[(*n)++] = cur.p;
    continue;
  bad:
    free(cur.p);
    for (int i = 0; i < *n; i++) free(w[i]);
    free(w);
    return -1;
  }
  w[*n] = NULL;
  *words = w;
  return 0;
}

static const char *base_name(const char *p)
{
  const char *b = strrchr(p, '/');
  return b && b[1] ? b + 1 : p;
}

/* the subcommands whose runs write a record (main.c's table, the spellings
 * included): a recorded command that names none of them is the analysis
 * of the bare `mbd-run [MODEL]` */
static const char *const rerun_cmds[] = {"info", "simulate", "fixedpoint", "stability", "sweep", "basin",
                                         "plot", "animate", "linearize", "linearise", "gsn", "mfpt", "analyse",
                                         "analyze"};

static int is_subcommand(const char *w)
{
  for (size_t i = 0; i < sizeof rerun_cmds / sizeof rerun_cmds[0]; i++)
    if (strcmp(w, rerun_cmds[i]) == 0) return 1;
  return 0;
}

static void rerun_usage(void)
{
  printf("usage: mbd-run rerun FILE [--model PATH] [-o OUT]\n"
         "Runs again the command recorded in FILE (any output of mbd-run: CSV, JSON, SVG, PNG, PDF, HTML)\n"
         "and compares the new result with the file.  The commands it reruns:\n ");
  for (size_t i = 0; i < sizeof rerun_cmds / sizeof rerun_cmds[0]; i++) printf(" %s", rerun_cmds[i]);
  printf("\n  and mbd-run [MODEL] (the paper's analysis).\n"
         "Exit 0: reproduced; 4: the result differs; 1: an error; 2: bad usage.  See mbd-run(1).\n");
}

static void remove_tree(const char *dir, int depth)
{
  DIR *d = opendir(dir);
  struct dirent *e;
  char p[4096];
  if (d) {
    while ((e = readdir(d))) {
      if (strcmp(e->d_name, ".") == 0 || strcmp(e->d_name, "..") == 0) continue;
      snprintf(p, sizeof p, "%s/%s", dir, e->d_name);
      struct stat st;
      if (lstat(p, &st) == 0 && S_ISDIR(st.st_mode) && depth < 4) remove_tree(p, depth + 1);
      else unlink(p);
    }
    closedir(d);
  }
  rmdir(dir);
}

static void show_key_diffs(const cli_record *a, const cli_record *b)
{
  int shown = 0;
  for (int i = 0; i < a->n; i++) {
    const char *v = cli_record_get(b, a->key[i]);
    if (strcmp(a->key[i], "record_sha256") == 0 || (v && strcmp(v, a->val[i]) == 0)) continue;
    printf("%s%s: %s -> %s", shown++ ? ", " : "  the records differ in ", a->key[i], a->val[i], v ? v : "(none)");
  }
  if (shown) printf("\n");
}

int cmd_rerun(int argc, char **argv)
{
  const char *file = NULL, *model = NULL, *out = NULL;
  buf old = {0}, neu = {0};
  str t = {0}, t2 = {0};
  cli_record rec, rec2;
  char **words = NULL, **args = NULL, tmpl[4096], msg[1200], hex[65], absmodel[4096], newpath[4400];
  int nw = 0, rc = 1, have_rec2 = 0, have_tmp = 0;
  fkind kind, kind2;
  size_t a0, b0, a1, b1;
  cli_record_init(&rec, "rerun");
  cli_record_init(&rec2, "rerun");
  for (int i = 0; i < argc; i++) {
    const char *s = argv[i];
    if (strcmp(s, "--help") == 0 || strcmp(s, "-h") == 0) {
      rerun_usage();
      return 0;
    }
    if (strcmp(s, "--model") == 0 || strcmp(s, "-o") == 0 || strcmp(s, "--out") == 0) {
      if (i + 1 >= argc) {
        cli_error("rerun: option '%s' needs a value", s);
        return 2;
      }
      if (s[1] == 'o' || s[2] == 'o') out = argv[++i];
      else model = argv[++i];
    } else if (strncmp(s, "--model=", 8) == 0) model = s + 8;
    else if (strncmp(s, "--out=", 6) == 0) out = s + 6;
    else if (s[0] == '-' && s[1]) {
      cli_error("rerun: unknown option '%s' (see mbd-run --help)", s);
      return 2;
    } else if (file) {
      cli_error("rerun: more than one file given ('%s' and '%s')", file, s);
      return 2;
    } else file = s;
  }
  if (!file) {
    cli_error("rerun: usage: mbd-run rerun FILE [--model PATH] [-o OUT]");
    return 2;
  }
  if (read_all(file, &old)) {
    cli_error("rerun: %s: %s", file, strerror(errno));
    return 1;
  }
  /* the record and its checksum */
  if (extract(&old, &kind, &t, &a0, &b0) || t.oom || cli_record_parse_text(&rec, t.p ? t.p : "")) {
    cli_error("rerun: %s: no record of an mbd-run run in the file (not written by mbd-run, or by one older "
              "than the records)", file);
    goto done;
  }
  if (cli_record_verify(&rec, msg, sizeof msg)) {
    cli_error("rerun: %s: %s: the record is not trusted, nothing is rerun", file, msg);
    goto done;
  }
  const char *command = cli_record_get(&rec, "command"), *mfile = cli_record_get(&rec, "model_file");
  const char *msha = cli_record_get(&rec, "model_sha256"), *output = cli_record_get(&rec, "output");
  const char *when = cli_record_get(&rec, "time");
  if (!command || !*command || !mfile || !msha || !output || !when) {
    cli_error("rerun: %s: the record lacks %s", file,
              !command || !*command ? "the command" : !mfile || !msha ? "the model file" : !output ? "the output" : "the time");
    goto done;
  }
  /* the model: the recorded file or --model, with the recorded hash */
  const char *mpath = model ? model : mfile;
  mbd_err err;
  if (mbd_sha256_file(mpath, hex, &err) != MBD_OK) {
    cli_error("rerun: %s: the model file cannot be read: %s%s", file, err.msg,
              model ? "" : " (give the model's file with --model PATH)");
    goto done;
  }
  if (strcmp(hex, msha) != 0) {
    cli_error("rerun: %s: the model file %s is not the one of the run: its SHA-256 is %s, the record's %s%s",
              file, mpath, hex, msha,
              model ? "" : " (it changed since; give the file that was used with --model PATH)");
    goto done;
  }
  if (!realpath(mpath, absmodel)) {
    cli_error("rerun: %s: %s", mpath, strerror(errno));
    goto done;
  }
  /* the command, its paths changed */
  if (split_words(command, &words, &nw) || nw < 1) {
    cli_error("rerun: %s: the recorded command cannot be read: %s", file, command);
    goto done;
  }
  if (!(args = calloc((size_t)nw + 8, sizeof *args))) {
    cli_error("out of memory");
    goto done;
  }
  int na = 0, has_model = 0;
  /* a relative model path (the common case) is kept: the same path in the
   * temporary directory leads to the checked file, so that what the
   * outputs say of the file stays the same */
  int rel_model = mfile[0] != '/' && !strstr(mfile, "..") && strlen(mfile) < 1024;
  args[na++] = "mbd-run";
  for (int i = 0; i < nw; i++) {
    const char *w = words[i];
    if (strcmp(w, "--resume") == 0) continue;
    if (strcmp(w, mfile) == 0) {
      args[na++] = rel_model ? words[i] : absmodel;
      has_model = 1;
    } else if ((strcmp(w, "--out") == 0 || strcmp(w, "--plot") == 0) && i + 1 < nw) {
      args[na++] = words[i];
      args[na++] = (char *)base_name(words[++i]);
    } else if (strncmp(w, "--out=", 6) == 0 || strncmp(w, "--plot=", 7) == 0) {
      char *eq = strchr(words[i], '=');
      memmove(eq + 1, base_name(eq + 1), strlen(base_name(eq + 1)) + 1);
      args[na++] = words[i];
    } else args[na++] = words[i];
  }
  if (!has_model) {   /* the default model was used: give the checked file */
    int at = na > 1 && is_subcommand(args[1]) ? 2 : 1;
    memmove(args + at + 1, args + at, sizeof *args * (size_t)(na - at));
    args[at] = absmodel;
    na++;
  }
  /* the recorded back end (codegen=interpreter or cc ...) again, so that
   * the new record says the same whatever the cache holds now (both back
   * ends give the same numbers); without a compiler here a cc run is
   * redone as --codegen auto decides, and the records may differ in codegen
   * only */
  {
    const char *cg = cli_record_get(&rec, "codegen"), *cc = mbd_codegen_cc();
    if (cg && strcmp(cg, "interpreter") == 0) {
      args[na++] = "--codegen";
      args[na++] = "off";
    } else if (cg && strncmp(cg, "cc ", 3) == 0 && cc && (!strchr(cc, '/') || access(cc, X_OK) == 0)) {
      args[na++] = "--codegen";
      args[na++] = "on";
    }
  }
  /* the recorded equations again: a record without the line was made with
   * the full equations (--reduce off, or before they were the default) */
  args[na++] = "--reduce";
  args[na++] = cli_record_get(&rec, "equations") ? "on" : "off";
  args[na] = NULL;
  /* the recorded time as SOURCE_DATE_EPOCH */
  struct tm tm;
  memset(&tm, 0, sizeof tm);
  if (sscanf(when, "%d-%d-%dT%d:%d:%dZ", &tm.tm_year, &tm.tm_mon, &tm.tm_mday, &tm.tm_hour, &tm.tm_min,
             &tm.tm_sec) != 6) {
    cli_error("rerun: %s: the record's time '%s' is not YYYY-MM-DDThh:mm:ssZ", file, when);
    goto done;
  }
  tm.tm_year -= 1900;
  tm.tm_mon -= 1;
  char epoch[32];
  snprintf(epoch, sizeof epoch, "%lld", (long long)timegm(&tm));
  const char *td = getenv("TMPDIR");
  snprintf(tmpl, sizeof tmpl, "%s/mbd-rerun.XXXXXX", td && *td ? td : "/tmp");
  if (!mkdtemp(tmpl)) {
    cli_error("rerun: cannot create a temporary directory %s: %s", tmpl, strerror(errno));
    goto done;
  }
  have_tmp = 1;
  if (rel_model && has_model) {
    char link[4200];
    snprintf(link, sizeof link, "%s/%s", tmpl, mfile);
    for (char *q = link + strlen(tmpl) + 1; (q = strchr(q, '/')); q++) {
      *q = '\0';
      mkdir(link, 0777);
      *q = '/';
    }
    if (symlink(absmodel, link) != 0) {
      cli_error("rerun: %s: %s", link, strerror(errno));
      goto done;
    }
  }
  printf("rerunning %s (%s, written %s by libmbd %s):\n  mbd-run %s\n", file, kind_name[kind], when,
         cli_record_get(&rec, "libmbd") ? cli_record_get(&rec, "libmbd") : "?", command);
  fflush(stdout);
  const char *prog = cli_record_argv0();
  char self[4096];
  int self_ok = prog && strchr(prog, '/') && realpath(prog, self);   /* before the child's chdir */
  pid_t pid = fork();
  if (pid < 0) {
    cli_error("rerun: fork: %s", strerror(errno));
    goto done;
  }
  if (pid == 0) {
    char so[4200];
    snprintf(so, sizeof so, "%s/.stdout", tmpl);
    int fd = open(strcmp(output, "-") == 0 ? so : "/dev/null", O_WRONLY | O_CREAT | O_TRUNC, 0666);
    if (fd < 0 || dup2(fd, 1) < 0 || chdir(tmpl) != 0) _exit(127);
    close(fd);
    setenv("SOURCE_DATE_EPOCH", epoch, 1);
    setenv("MBD_RUN_REPLAY_COMMAND", command, 1);
    setenv("MBD_RUN_REPLAY_MODEL_FILE", mfile, 1);
    /* this program again, as it was started (under a wrapper such as
     * valgrind /proc/self/exe is the wrapper), else /proc/self/exe */
    if (self_ok) execv(self, args);
    else if (prog && !strchr(prog, '/')) execvp(prog, args);
    execv("/proc/self/exe", args);
    _exit(127);
  }
  int status = 0;
  while (waitpid(pid, &status, 0) < 0 && errno == EINTR) {}
  int code = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + (WIFSIGNALED(status) ? WTERMSIG(status) : 0);
  snprintf(newpath, sizeof newpath, "%s/%s", tmpl, strcmp(output, "-") == 0 ? ".stdout" : output);
  if (read_all(newpath, &neu) || (strcmp(output, "-") == 0 && neu.n == 0)) {
    cli_error("rerun: %s: the rerun (exit status %d) wrote no %s", file, code,
              strcmp(output, "-") == 0 ? "standard output" : output);
    goto done;
  }
  /* the comparison */
  if (neu.n == old.n && memcmp(neu.p, old.p, old.n) == 0) {
    printf("reproduced: the new %s equals %s bit for bit (%zu bytes, the record included)\n", kind_name[kind],
           file, old.n);
    rc = 0;
  } else {
    if (extract(&neu, &kind2, &t2, &a1, &b1) == 0 && !t2.oom && cli_record_parse_text(&rec2, t2.p ? t2.p : "") == 0)
      have_rec2 = 1;
    int same_data = a0 != b0 && have_rec2 && kind2 == kind && old.n - (b0 - a0) == neu.n - (b1 - a1) &&
                    memcmp(old.p, neu.p, a0) == 0 && a0 == a1 &&
                    memcmp(old.p + b0, neu.p + b1, old.n - b0) == 0;
    if (same_data) {
      printf("reproduced: the new result equals %s bit for bit (the record aside)\n", file);
      show_key_diffs(&rec, &rec2);
      rc = 0;
    } else {
      printf("NOT reproduced: the new %s differs from %s\n", kind_name[kind], file);
      if (have_rec2) show_key_diffs(&rec, &rec2);
      if (kind == F_PNG) {
        long npix;
        int worst = png_diff(&old, &neu, &npix);
        if (worst < 0) printf("  the pictures differ in size (or cannot be read)\n");
        else printf("  largest difference %d of 255 in a colour channel; %ld pixels differ\n", worst, npix);
      } else if (kind == F_PDF) {
        size_t k = 0;
        while (k < old.n && k < neu.n && old.p[k] == neu.p[k]) k++;
        printf("  the PDF files differ from byte %zu (no numeric comparison of PDF)\n", k);
      } else {
        diff d;
        /* the texts without their records */
        str x = {0}, y = {0};
        str_add(&x, old.p, a0);
        str_add(&x, old.p + b0, old.n - b0);
        str_add(&y, neu.p, have_rec2 ? a1 : 0);
        str_add(&y, neu.p + (have_rec2 ? b1 : 0), neu.n - (have_rec2 ? b1 : 0));
        text_diff(x.p ? x.p : "", x.n, y.p ? y.p : "", y.n, &d);
        /* the line numbers in the old file: the record's lines counted back in */
        long rl = 0;
        for (size_t k = a0; k < b0; k++) rl += old.p[k] == '\n';
        if (d.structure)
          printf("  the texts differ other than in numbers, from line %ld of %s: '%.*s' then, '%.*s' now\n",
                 d.sline + (d.sat >= a0 ? rl : 0), file, piece(d.sold), d.sold ? d.sold : "", piece(d.snew),
                 d.snew ? d.snew : "");
        free(x.p);
        free(y.p);
        if (d.count)
          printf("  largest numeric difference %.6g (relative %.3g) at line %ld of %s: %.17g then, %.17g now; "
                 "%ld numbers differ\n",
                 d.max_abs, d.max_rel, d.line + (d.at >= a0 ? rl : 0), file, d.old_v, d.new_v, d.count);
        else if (!d.structure) printf("  no number differs\n");
      }
      rc = 4;
    }
  }
  if (code != 0) printf("  (the rerun exited with status %d)\n", code);
  if (out) {
    cli_file cf;
    if (cli_file_open(&cf, out)) {
      rc = 1;
      goto done;
    }
    fwrite(neu.p, 1, neu.n, cf.f);
    if (cli_file_commit(&cf)) {
      rc = 1;
      goto done;
    }
    printf("the new result written to %s\n", out);
  }
done:
  if (have_tmp) remove_tree(tmpl, 0);
  for (int i = 0; i < nw; i++) free(words[i]);
  free(words);
  free(args);
  free(old.p);
  free(neu.p);
  free(t.p);
  free(t2.p);
  cli_record_free(&rec);
  cli_record_free(&rec2);
  return rc;
}
