/* tests/test_fuzz_replay.c — replays the fuzz corpus through the fuzz
 * harnesses' entry point (LLVMFuzzerTestOneInput of tests/fuzz/fuzz_*.c), so
 * that `make check` (gcc, no libFuzzer) exercises every crash found so far
 * (tests/fuzz/regress/<harness>/) and the seeds.  Built once per harness:
 *   -DREPLAY_XML   fuzz_xml.c:  models/, tests/xml/, tests/models/, regress/xml/
 *                  plus the limit checks of doc/limits.md (loader, parser,
 *                  graph, tape, gait)
 *   -DREPLAY_EXPR  fuzz_expr.c: tests/fuzz/seed/expr/, regress/expr/
 *   -DREPLAY_CLI   fuzz_cli.c:  tests/fuzz/seed/cli/, regress/cli/, and the
 *                  --set count limit
 * A harness aborts on a broken contract (a failure without message, a print
 * that does not parse back), so a regression is a crash of this program; the
 * sanitizer build (CI) and `make check-valgrind` also catch memory errors and
 * leaks on these inputs.  Environment: MBD_TEST_LIGHT=1 skips the two checks
 * that need hundreds of MB (set by check-valgrind; also skipped under ASan). */
#include <dirent.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "libmbd/mbd.h"
#include "tests/tap.h"

#ifndef MBD_SRCDIR
#define MBD_SRCDIR "."
#endif

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

static unsigned char *read_all(const char *path, size_t *len)
{
  FILE *f = fopen(path, "rb");
  unsigned char *buf = NULL;
  size_t cap = 0, n = 0;
  if (!f) return NULL;
  for (;;) {
    if (n == cap) {
      unsigned char *nb = realloc(buf, cap ? 2 * cap : 4096);
      if (!nb) { free(buf); fclose(f); return NULL; }
      buf = nb;
      cap = cap ? 2 * cap : 4096;
    }
    size_t r = fread(buf + n, 1, cap - n, f);
    n += r;
    if (r == 0) break;
  }
  fclose(f);
  *len = n;
  return buf;
}

static int regular_name(const struct dirent *e)
{
  return e->d_name[0] != '.' && strcmp(e->d_name, "README") != 0;
}

/* Replay every file of SRCDIR/dir through the harness (one TAP line each);
 * returns the number of files. */
static int replay_dir(const char *dir, int required)
{
  char path[4096];
  struct dirent **list = NULL;
  int n;
  snprintf(path, sizeof path, "%s/%s", MBD_SRCDIR, dir);
  n = scandir(path, &list, regular_name, alphasort);
  if (n < 0) {
    if (required) tap_ok(0, "replay: directory %s exists", dir);
    else tap_diag("replay: no directory %s (nothing to replay)", dir);
    return 0;
  }
  for (int i = 0; i < n; i++) {
    size_t len = 0;
    unsigned char *buf;
    snprintf(path, sizeof path, "%s/%s/%s", MBD_SRCDIR, dir, list[i]->d_name);
    buf = read_all(path, &len);
    if (!buf) {
      tap_ok(0, "replay %s/%s: readable", dir, list[i]->d_name);
    } else {
      int r = LLVMFuzzerTestOneInput(buf, len);
      tap_ok(r == 0, "replay %s/%s (%zu bytes): handled without a crash", dir, list[i]->d_name,
             len);
      free(buf);
    }
    free(list[i]);
  }
  free(list);
  return n;
}

/* ---------------------------------------------------------------- limits */
#ifdef REPLAY_XML
/* The MBD_SYM_MAX_NODES and MBD_TAPE_MAX_INSTR checks need ~1 GB and some
 * seconds; they are skipped under AddressSanitizer (several times slower and
 * larger) and with MBD_TEST_LIGHT=1 (valgrind). */
static int light(void)
{
  const char *e = getenv("MBD_TEST_LIGHT");
#if defined(__SANITIZE_ADDRESS__)
  return 1;
#elif defined(__has_feature)
#if __has_feature(address_sanitizer)
  return 1;
#endif
#endif
  return e && *e && strcmp(e, "0") != 0;
}


/* code and a message containing `word` */
static int refused(int code, const mbd_err *e, int want, const char *word)
{
  return code == want && e->code == want && strstr(e->msg, word) != NULL;
}

typedef struct sbuf {
  char *s;
  size_t n, cap;
} sbuf;

static void sb_put(sbuf *b, const char *t)
{
  size_t k = strlen(t);
  if (b->n + k + 1 > b->cap) {
    size_t nc = b->cap ? b->cap : 1024;
    while (b->n + k + 1 > nc) nc *= 2;
    b->s = realloc(b->s, nc);
    if (!b->s) abort();
    b->cap = nc;
  }
  memcpy(b->s + b->n, t, k + 1);
  b->n += k;
}

static const char model_head[] =
    "<?xml version=\"1.0\"?>\n<model name=\"limits\">\n"
    "  <param name=\"m\" value=\"1\"/>\n  <world gravity=\"9.81\" slope=\"0\"/>\n";

/* A chain of `depth` nested bodies, each a hinge with a point mass. */
static char *nested_model(int depth)
{
  sbuf b = {0};
  char t[160];
  sb_put(&b, model_head);
  for (int i = 0; i < depth; i++) {
    snprintf(t, sizeof t, "<body name=\"b%d\" pos=\"0, -0.1\"><joint name=\"q%d\" type=\"hinge\"/>"
             "<mass name=\"m%d\" mass=\"m\" pos=\"0, -0.1\"/>\n", i, i, i);
    sb_put(&b, t);
  }
  for (int i = 0; i < depth; i++) sb_put(&b, "</body>");
  sb_put(&b, "\n</model>\n");
  return b.s;
}

static char *many_params(int n)
{
  sbuf b = {0};
  char t[96];
  sb_put(&b, "<?xml version=\"1.0\"?>\n<model name=\"limits\">\n");
  for (int i = 0; i < n; i++) {
    snprintf(t, sizeof t, "<param name=\"p%d\" value=\"%d\"/>\n", i, i);
    sb_put(&b, t);
  }
  sb_put(&b, "<world gravity=\"9.81\" slope=\"0\"/>\n"
             "<body name=\"b\"><joint name=\"q\" type=\"hinge\"/><mass name=\"mb\" mass=\"1\" pos=\"0, -1\"/></body>\n"
             "</model>\n");
  return b.s;
}

/* `nq` slide coordinates (one body each, nested), a section with `nindep`
 * independent variables (the coordinates, then their rates). */
static char *section_model(int nq, int nindep)
{
  sbuf b = {0};
  char t[200];
  sb_put(&b, model_head);
  for (int i = 0; i < nq; i++) {
    snprintf(t, sizeof t, "<body name=\"b%d\"><joint name=\"s%d\" type=\"slide\" axis=\"%d %d\"/>"
             "<mass name=\"m%d\" mass=\"m\" pos=\"0, 0\"/>\n", i, i, i % 2 ? 0 : 1, i % 2 ? 1 : 0, i);
    sb_put(&b, t);
  }
  sb_put(&b, "<contact name=\"foot\" shape=\"circle\" center=\"0, 0\" radius=\"0\"/>\n");
  for (int i = 0; i < nq; i++) sb_put(&b, "</body>");
  sb_put(&b, "\n<section after=\"foot\" independent=\"");
  for (int i = 0; i < nindep; i++) {
    snprintf(t, sizeof t, "%ss%d%s", i ? " " : "", i % nq, i >= nq ? "'" : "");
    sb_put(&b, t);
  }
  sb_put(&b, "\"/>\n<initial>");
  sb_put(&b, "<coordinate name=\"s1\" value=\"1\"/>");
  sb_put(&b, "</initial>\n</model>\n");
  return b.s;
}

static void limits_xml(void)
{
  mbd_err e;
  mbd_spec *s;
  char *x;

  /* file size */
  {
    size_t n = (size_t)MBD_XML_MAX_BYTES + 1;
    char *big = malloc(n), path[] = "/tmp/mbd-limits-XXXXXX";
    int fd;
    if (!big) abort();
    memset(big, ' ', n);
    memcpy(big, "<model", 6);
    s = mbd_xml_load_memory(big, n, "big.xml", &e);
    tap_ok(!s && refused(e.code, &e, MBD_ELIMIT, "too large"),
           "limit MBD_XML_MAX_BYTES: a %zu-byte buffer is refused (%s)", n, e.msg);
    mbd_spec_free(s);
    fd = mkstemp(path);
    if (fd >= 0 && write(fd, big, n) == (ssize_t)n) {
      close(fd);
      s = mbd_xml_load(path, &e);
      tap_ok(!s && refused(e.code, &e, MBD_ELIMIT, "too large") && strstr(e.msg, path),
             "limit MBD_XML_MAX_BYTES: a %zu-byte file is refused, naming it (%s)", n, e.msg);
      mbd_spec_free(s);
    } else {
      tap_ok(0, "limit MBD_XML_MAX_BYTES: temporary file written");
      if (fd >= 0) close(fd);
    }
    unlink(path);
    free(big);
  }

  /* body nesting */
  x = nested_model(MBD_XML_MAX_DEPTH);
  s = mbd_xml_load_memory(x, strlen(x), "deep.xml", &e);
  tap_ok(s != NULL, "limit MBD_XML_MAX_DEPTH: %d nested bodies are read (%s)", MBD_XML_MAX_DEPTH,
         s ? "ok" : e.msg);
  mbd_spec_free(s);
  free(x);
  x = nested_model(MBD_XML_MAX_DEPTH + 1);
  s = mbd_xml_load_memory(x, strlen(x), "deep.xml", &e);
  tap_ok(!s && refused(e.code, &e, MBD_ELIMIT, "nested deeper than") && strstr(e.msg, "deep.xml:"),
         "limit MBD_XML_MAX_DEPTH: %d nested bodies are refused with file:line (%s)",
         MBD_XML_MAX_DEPTH + 1, e.msg);
  mbd_spec_free(s);
  free(x);

  /* item counts */
  x = many_params(MBD_XML_MAX_ITEMS);
  s = mbd_xml_load_memory(x, strlen(x), "items.xml", &e);
  tap_ok(s && s->n_params == MBD_XML_MAX_ITEMS, "limit MBD_XML_MAX_ITEMS: %d params are read (%s)",
         MBD_XML_MAX_ITEMS, s ? "ok" : e.msg);
  mbd_spec_free(s);
  free(x);
  x = many_params(MBD_XML_MAX_ITEMS + 1);
  s = mbd_xml_load_memory(x, strlen(x), "items.xml", &e);
  tap_ok(!s && refused(e.code, &e, MBD_ELIMIT, "more than") && strstr(e.msg, "param"),
         "limit MBD_XML_MAX_ITEMS: %d params are refused (%s)", MBD_XML_MAX_ITEMS + 1, e.msg);
  mbd_spec_free(s);
  free(x);

  /* gait: independent section variables */
  {
    int nq = MBD_GAIT_MAX_NV / 2 + 1;
    for (int k = 0; k < 2; k++) {
      int nv = k ? MBD_GAIT_MAX_NV + 1 : MBD_GAIT_MAX_NV;
      mbd_model *m;
      mbd_gait_opts go;
      mbd_gait *gt = NULL;
      x = section_model(nq, nv);
      s = mbd_xml_load_memory(x, strlen(x), "nv.xml", &e);
      m = s ? mbd_compile(s, &e) : NULL;
      if (m) {
        mbd_gait_opts_default(&go);
        gt = mbd_gait_alloc(m, &go, &e);
      }
      if (k == 0)
        tap_ok(gt != NULL, "limit MBD_GAIT_MAX_NV: a section with %d independent variables is "
               "accepted (%s)", nv, gt ? "ok" : e.msg);
      else
        tap_ok(m && !gt && refused(e.code, &e, MBD_ELIMIT, "independent"),
               "limit MBD_GAIT_MAX_NV: a section with %d independent variables is refused (%s)",
               nv, e.msg);
      mbd_gait_free(gt);
      mbd_model_free(m);
      mbd_spec_free(s);
      free(x);
    }
  }
}

static void limits_sym(void)
{
  mbd_err e;
  mbd_sym *g = mbd_sym_alloc();
  mbd_node r;
  int col;
  char *t;
  size_t n;

  /* expression length: 65536 bytes (internal PARSE_MAX_TEXT) */
  n = 65536;
  t = malloc(n + 2);
  for (size_t i = 0; i < n; i += 2) memcpy(t + i, "x+", 2);
  t[n - 1] = 'y';
  t[n] = '\0';
  r = mbd_sym_parse(g, t, NULL, NULL, &col, &e);
  tap_ok(r != MBD_NODE_ERR, "limit expression text: %zu bytes are parsed (%s)", n,
         r != MBD_NODE_ERR ? "ok" : e.msg);
  {
    char *u = malloc(n + 3);
    memcpy(u, t, n);
    memcpy(u + n, "+z", 3);
    r = mbd_sym_parse(g, u, NULL, NULL, &col, &e);
    tap_ok(r == MBD_NODE_ERR && refused(e.code, &e, MBD_ELIMIT, "longer than 65536"),
           "limit expression text: %zu bytes are refused (%s)", n + 2, e.msg);
    free(u);
  }
  free(t);

  /* nesting depth */
  for (int k = 0; k < 2; k++) {
    int d = MBD_SYM_MAX_DEPTH + k;
    t = malloc(2 * (size_t)d + 2);
    memset(t, '(', (size_t)d);
    t[d] = 'x';
    memset(t + d + 1, ')', (size_t)d);
    t[2 * d + 1] = '\0';
    r = mbd_sym_parse(g, t, NULL, NULL, &col, &e);
    if (k == 0)
      tap_ok(r != MBD_NODE_ERR, "limit MBD_SYM_MAX_DEPTH: %d nested parentheses are parsed (%s)",
             d, r != MBD_NODE_ERR ? "ok" : e.msg);
    else
      tap_ok(r == MBD_NODE_ERR && refused(e.code, &e, MBD_ELIMIT, "nested too deeply") &&
             strstr(e.msg, "column"),
             "limit MBD_SYM_MAX_DEPTH: %d nested parentheses are refused with a column (%s)", d,
             e.msg);
    free(t);
  }
  /* deep nesting through prefix operators and ^ as well */
  t = malloc(4 * (size_t)MBD_SYM_MAX_DEPTH + 8);
  t[0] = '\0';
  for (int i = 0; i <= MBD_SYM_MAX_DEPTH; i++) strcat(t, "x^-");
  strcat(t, "x");
  r = mbd_sym_parse(g, t, NULL, NULL, &col, &e);
  tap_ok(r == MBD_NODE_ERR && refused(e.code, &e, MBD_ELIMIT, "nested too deeply"),
         "limit MBD_SYM_MAX_DEPTH: a chain of %d '^-' is refused (%s)", MBD_SYM_MAX_DEPTH + 1,
         e.msg);
  free(t);

  /* name length */
  for (int k = 0; k < 2; k++) {
    int len = MBD_SYM_MAX_NAME + k;
    t = malloc((size_t)len + 8);
    memcpy(t, "1+", 2);
    memset(t + 2, 'a', (size_t)len);
    t[len + 2] = '\0';
    r = mbd_sym_parse(g, t, NULL, NULL, &col, &e);
    if (k == 0)
      tap_ok(r != MBD_NODE_ERR, "limit MBD_SYM_MAX_NAME: a %d-byte name is parsed (%s)", len,
             r != MBD_NODE_ERR ? "ok" : e.msg);
    else
      tap_ok(r == MBD_NODE_ERR && refused(e.code, &e, MBD_ELIMIT, "name longer than") &&
             col == 3,
             "limit MBD_SYM_MAX_NAME: a %d-byte name is refused at column 3 (col %d: %s)", len,
             col, e.msg);
    free(t);
  }
  t = malloc(MBD_SYM_MAX_NAME + 2);
  memset(t, 'b', MBD_SYM_MAX_NAME + 1);
  t[MBD_SYM_MAX_NAME + 1] = '\0';
  r = mbd_sym_var(g, t);
  tap_ok(r == MBD_NODE_ERR && mbd_sym_status(g, &e) == MBD_ELIMIT,
         "limit MBD_SYM_MAX_NAME: mbd_sym_var with a %d-byte name is refused (%s)",
         MBD_SYM_MAX_NAME + 1, e.msg);
  free(t);
  mbd_sym_free(g);

  /* graph nodes */
  if (light()) {
    tap_diag("sanitizer build or MBD_TEST_LIGHT: skipping the MBD_SYM_MAX_NODES check (about 1 GB)");
  } else {
    mbd_node last = 0;
    long i;
    g = mbd_sym_alloc();
    for (i = 0; i < (long)MBD_SYM_MAX_NODES + 8; i++) {
      last = mbd_sym_const(g, (double)i + 0.5);
      if (last == MBD_NODE_ERR) break;
    }
    tap_ok(last == MBD_NODE_ERR && mbd_sym_status(g, &e) == MBD_ELIMIT &&
           mbd_sym_node_count(g) <= (size_t)MBD_SYM_MAX_NODES && strstr(e.msg, "nodes"),
           "limit MBD_SYM_MAX_NODES: node %ld is refused, sticky (%s)", i + 1, e.msg);
    tap_ok(mbd_sym_add(g, 0, 0) == MBD_NODE_ERR,
           "limit MBD_SYM_MAX_NODES: later constructors fail too");
    mbd_sym_free(g);
  }

  /* tape instructions: MBD_TAPE_MAX_INSTR outputs of one node */
  if (light()) {
    tap_diag("sanitizer build or MBD_TEST_LIGHT: skipping the MBD_TAPE_MAX_INSTR check (256 MB)");
  } else {
    size_t no = (size_t)MBD_TAPE_MAX_INSTR;
    mbd_node *outs = malloc(no * sizeof *outs), x;
    mbd_tape *tp;
    g = mbd_sym_alloc();
    x = mbd_sym_var(g, "x");
    for (size_t i = 0; i < no; i++) outs[i] = x;
    tp = mbd_tape_compile(g, 1, &x, no, outs, &e);
    tap_ok(!tp && refused(e.code, &e, MBD_ELIMIT, "instructions"),
           "limit MBD_TAPE_MAX_INSTR: a tape of %zu+1 instructions is refused (%s)", no, e.msg);
    mbd_tape_free(tp);
    tp = mbd_tape_compile(g, 1, &x, no + 1, outs, &e);   /* count checked first */
    tap_ok(!tp && e.code == MBD_ELIMIT,
           "limit MBD_TAPE_MAX_INSTR: %zu outputs are refused (%s)", no + 1, e.msg);
    mbd_tape_free(tp);
    mbd_sym_free(g);
    free(outs);
  }
}
#endif /* REPLAY_XML */

#ifdef REPLAY_CLI
#include "mbd-run/cli.h"
static void limits_cli(void)
{
  char *argv[2 * CLI_MAX_SET + 4];
  char words[CLI_MAX_SET + 1][16];
  cli_opts o;
  int argc;
  for (int k = 0; k < 2; k++) {
    int n = CLI_MAX_SET + k;
    argc = 0;
    for (int i = 0; i < n; i++) {
      snprintf(words[i], sizeof words[i], "p%d=1", i);
      argv[argc++] = "--set";
      argv[argc++] = words[i];
    }
    argv[argc] = NULL;
    int r = cli_parse(argc, argv, "simulate", "set", &o);
    if (k == 0)
      tap_ok(r == 0 && o.n_set == n, "limit CLI_MAX_SET: %d --set options are taken", n);
    else
      tap_ok(r != 0, "limit CLI_MAX_SET: %d --set options are refused", n);
  }
}
#endif

int main(void)
{
  int n = 0;
#if defined(REPLAY_XML)
  n += replay_dir("models", 1);
  n += replay_dir("tests/xml", 1);
  n += replay_dir("tests/models", 1);
  n += replay_dir("tests/fuzz/regress/xml", 0);
  limits_xml();
  limits_sym();
#elif defined(REPLAY_EXPR)
  n += replay_dir("tests/fuzz/seed/expr", 1);
  n += replay_dir("tests/fuzz/regress/expr", 0);
#elif defined(REPLAY_CLI)
  n += replay_dir("tests/fuzz/seed/cli", 1);
  n += replay_dir("tests/fuzz/regress/cli", 0);
  limits_cli();
#else
#error "define REPLAY_XML, REPLAY_EXPR or REPLAY_CLI"
#endif
  tap_diag("%d corpus files replayed", n);
  return tap_done();
}
