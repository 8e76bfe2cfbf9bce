/* mbd-run/record.c — the record of a run in every output (see record.h). */
#define _DEFAULT_SOURCE   /* timegm, gmtime_r */
#include "mbd-run/record.h"

#include "libmbd/tape/codegen.h"

#include <errno.h>
#include <stdarg.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "mbd-run/cli.h"

static char *command_line;   /* argv[1..], shell-quoted */
static const char *program;  /* argv[0] */
static const cli_record *current;

/* one word for a POSIX shell: as it is when it needs no quotes, else in
 * single quotes (a quote as '\'') */
static size_t shell_word(char *buf, size_t size, const char *s)
{
  size_t k = 0;
  int plain = *s != '\0';
  for (const char *p = s; *p; p++)
    if (!strchr("abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ0123456789_-+=./:,@%^", *p)) plain = 0;
  if (plain) return (size_t)snprintf(buf, size, "%s", s);
  if (k < size) buf[k] = '\'';
  k++;
  for (const char *p = s; *p; p++) {
    const char *piece = *p == '\'' ? "'\\''" : NULL;
    if (piece) {
      for (const char *q = piece; *q; q++, k++)
        if (k < size) buf[k] = *q;
    } else {
      if (k < size) buf[k] = *p;
      k++;
    }
  }
  if (k < size) buf[k] = '\'';
  k++;
  if (size) buf[k < size ? k : size - 1] = '\0';
  return k;
}

const char *cli_record_argv0(void) { return program; }

void cli_record_argv(int argc, char **argv)
{
  size_t len = 1;
  program = argc > 0 ? argv[0] : NULL;
  for (int i = 1; i < argc; i++) len += shell_word(NULL, 0, argv[i]) + 1;
  free(command_line);
  if (!(command_line = malloc(len))) return;
  size_t k = 0;
  command_line[0] = '\0';
  for (int i = 1; i < argc; i++) {
    if (i > 1) command_line[k++] = ' ';
    k += shell_word(command_line + k, len - k, argv[i]);
  }
  command_line[k] = '\0';
}

/* ---- the record ---- */

const char *cli_record_g(double x, char buf[32])
{
  /* the shortest of %.15g, %.16g, %.17g that reads back as x */
  for (int prec = 15; prec <= 17; prec++) {
    snprintf(buf, 32, "%.*g", prec, x);
    if (strtod(buf, NULL) == x) break;
  }
  return buf;
}

void cli_record_init(cli_record *r, const char *cmd)
{
  memset(r, 0, sizeof *r);
  snprintf(r->cmd, sizeof r->cmd, "%s", cmd);
}

void cli_record_free(cli_record *r)
{
  for (int i = 0; i < r->n; i++) {
    free(r->key[i]);
    free(r->val[i]);
  }
  free(r->key);
  free(r->val);
  memset(r, 0, sizeof *r);
}

const char *cli_record_get(const cli_record *r, const char *key);
static const char *lookup(const cli_record *r, const char *key)
{
  for (int i = 0; i < r->n; i++)
    if (strcmp(r->key[i], key) == 0) return r->val[i];
  return NULL;
}

static void put(cli_record *r, const char *key, const char *val)
{
  char clean[2048];
  if (r->n == r->cap) {
    int cap = r->cap ? 2 * r->cap : 32;
    char **k = realloc(r->key, (size_t)cap * sizeof *k);
    if (k) r->key = k;
    char **v = realloc(r->val, (size_t)cap * sizeof *v);
    if (v) r->val = v;
    if (!k || !v) {
      r->oom = 1;
      return;
    }
    r->cap = cap;
  }
  cli_text_quote(val, clean, sizeof clean);   /* one line, printable */
  r->key[r->n] = strdup(key);
  r->val[r->n] = strdup(clean);
  if (!r->key[r->n] || !r->val[r->n]) {
    free(r->key[r->n]);
    free(r->val[r->n]);
    r->oom = 1;
    return;
  }
  r->n++;
}

void cli_record_add(cli_record *r, const char *key, const char *fmt, ...)
{
  char buf[2048];
  va_list ap;
  va_start(ap, fmt);
  vsnprintf(buf, sizeof buf, fmt, ap);
  va_end(ap);
  put(r, key, buf);
}

const char *cli_record_get(const cli_record *r, const char *key) { return lookup(r, key); }

int cli_record_model(cli_record *r, const mbd_model *m, const char *path)
{
  mbd_prov p;
  mbd_err err;
  char key[160], g[32], stamp[32];
  const char *replay;
  (void)path;   /* m->file: the path the model was read from */
  if (mbd_prov_fill(&p, m, NULL, &err) != MBD_OK) {
    cli_error("%s", err.msg);
    return -1;
  }
  time_t t = time(NULL);
  const char *sde = getenv("SOURCE_DATE_EPOCH");
  if (sde && *sde) {
    char *end;
    errno = 0;
    long long v = strtoll(sde, &end, 10);
    if (!*end && errno == 0 && v >= 0) t = (time_t)v;
  }
  struct tm tm;
  gmtime_r(&t, &tm);
  strftime(stamp, sizeof stamp, "%Y-%m-%dT%H:%M:%SZ", &tm);
  cli_record_add(r, "libmbd", "%s", p.version);
#ifdef MBD_HAVE_MPI
  cli_record_add(r, "features", "%s cairo mpi", p.features);
#else
  cli_record_add(r, "features", "%s cairo", p.features);
#endif
  /* the back end that ran the equations (cli_codegen resolved --codegen
   * before): a note, as both give the same bits */
  if (mbd_tape_is_compiled(m->tape_dyn))
    cli_record_add(r, "codegen", "cc %s -O1", mbd_codegen_cc() ? mbd_codegen_cc() : "?");
  else
    cli_record_add(r, "codegen", "interpreter");
  cli_record_add(r, "time", "%s", stamp);
  /* rerun (cmd_rerun.c) runs the recorded command with the paths changed:
   * it gives the child the original's command and model file to record */
  replay = getenv("MBD_RUN_REPLAY_COMMAND");
  cli_record_add(r, "command", "%s", replay ? replay : command_line ? command_line : "");
  cli_record_add(r, "model", "%s", p.model);
  replay = getenv("MBD_RUN_REPLAY_MODEL_FILE");
  cli_record_add(r, "model_file", "%s", replay ? replay : p.file);
  cli_record_add(r, "model_sha256", "%s", p.sha256);
  /* the reduced equations per holonomic mode (MBD_REDUCE=1 at load) give
   * results that differ from the full equations' at the integration error */
  if (m->n_red > 0) cli_record_add(r, "equations", "reduced per holonomic mode (MBD_REDUCE=1, %d modes)", m->n_red);
  for (int i = 0; i < p.np; i++) {
    snprintf(key, sizeof key, "param.%s", p.p_names[i]);
    cli_record_add(r, key, "%s", cli_record_g(p.p_values[i], g));
  }
  mbd_prov_free(&p);
  current = r;
  return 0;
}

const cli_record *cli_record_current(void) { return current; }

void cli_record_sim(cli_record *r, const char *prefix, const mbd_sim_opts *so)
{
  char key[64], g[32];
  snprintf(key, sizeof key, "%s.method", prefix);
  cli_record_add(r, key, "%s", mbd_integ_name(so->method));
  snprintf(key, sizeof key, "%s.dt", prefix);
  cli_record_add(r, key, "%s", cli_record_g(so->dt, g));
  snprintf(key, sizeof key, "%s.rtol", prefix);
  cli_record_add(r, key, "%s", cli_record_g(so->rtol, g));
  snprintf(key, sizeof key, "%s.atol", prefix);
  cli_record_add(r, key, "%s", cli_record_g(so->atol, g));
  snprintf(key, sizeof key, "%s.step_time_max", prefix);
  cli_record_add(r, key, "%s", cli_record_g(so->step_time_max, g));
}

void cli_record_gait(cli_record *r, const mbd_gait_opts *go)
{
  char g[32];
  cli_record_sim(r, "sim", &go->sim);
  cli_record_add(r, "map_steps", "%d", go->map_steps);
  cli_record_add(r, "jacobian", "%s", mbd_jac_name(go->jac));
  cli_record_add(r, "fd_step", "%s", cli_record_g(go->fd_step, g));
  cli_record_add(r, "max_iter", "%d", go->max_iter);
  cli_record_add(r, "newton_tol", "%s", cli_record_g(go->tol, g));
  cli_record_add(r, "fp_tol", "%s", cli_record_g(go->fp_tol, g));
}

int cli_record_opts(cli_record *r, const char *cmd, const mbd_model *m, const cli_opts *o, int gait)
{
  char g[32];
  cli_record_init(r, cmd);
  if (cli_record_model(r, m, m->file)) return -1;
  if (gait) cli_record_gait(r, &o->gait);
  else cli_record_sim(r, "sim", &o->gait.sim);
  if (o->steps >= 0) cli_record_add(r, "steps", "%d", o->steps);
  if (o->tmax > 0) cli_record_add(r, "tmax", "%s", cli_record_g(o->tmax, g));
  cli_record_add(r, "guess", "%s", o->have_vec ? o->vec : "model");
  if (r->oom) {
    cli_error("out of memory");
    return -1;
  }
  return 0;
}

void cli_record_vec(cli_record *r, const char *key, const double *v, int n)
{
  char buf[1024], g[32];
  size_t len = 0;
  buf[0] = '\0';
  for (int i = 0; i < n && len < sizeof buf; i++)
    len += (size_t)snprintf(buf + len, sizeof buf - len, "%s%s", i ? "," : "", cli_record_g(v[i], g));
  put(r, key, buf);
}

int cli_record_is_note(const char *key)
{
  static const char *const notes[] = {"features", "codegen", "time",      "command",      "model_file",
                                      "output",   "threads", "mpi_ranks", "record_sha256"};
  for (size_t i = 0; i < sizeof notes / sizeof notes[0]; i++)
    if (strcmp(key, notes[i]) == 0) return 1;
  return 0;
}

void cli_record_output(const char *path, char *buf, size_t size)
{
  const char *b = strrchr(path, '/');
  snprintf(buf, size, "%s", b && b[1] ? b + 1 : path);
}

/* the lines of the record (without output and the checksum) */
static char *lines(const cli_record *r, size_t *len)
{
  size_t n = 64;
  for (int i = 0; i < r->n; i++) n += strlen(r->key[i]) + strlen(r->val[i]) + 4;
  char *t = malloc(n);
  if (!t) return NULL;
  size_t k = (size_t)snprintf(t, n, "# mbd-run %s record %d\n", r->cmd, CLI_RECORD_VERSION);
  for (int i = 0; i < r->n; i++) k += (size_t)snprintf(t + k, n - k, "# %s=%s\n", r->key[i], r->val[i]);
  *len = k;
  return t;
}

char *cli_record_text(const cli_record *r, const char *output)
{
  char hex[65], clean[2048];
  size_t len;
  /* the record as read back: output as stored (quoted), then the checksum */
  char *t = lines(r, &len);
  if (!t) return NULL;
  cli_text_quote(output ? output : "-", clean, sizeof clean);
  size_t n = len + strlen(clean) + 128;
  char *u = realloc(t, n);
  if (!u) {
    free(t);
    return NULL;
  }
  len += (size_t)snprintf(u + len, n - len, "# output=%s\n", clean);
  mbd_sha256_hex(u, len, hex);
  snprintf(u + len, n - len, "# record_sha256=%s\n", hex);
  return u;
}

void cli_record_write(FILE *f, const cli_record *r, const char *output)
{
  char *t = cli_record_text(r, output);
  if (t) fputs(t, f);
  else fputs("# out of memory writing the record\n", f);
  free(t);
}

void cli_record_json(FILE *f, const cli_record *r, const char *output, int script)
{
  char *t = cli_record_text(r, output);
  void (*str)(FILE *, const char *) = script ? json_str_script : json_str;
  fputs("\"provenance\": {", f);
  for (char *p = t, *nl; p && *p; p = nl + 1) {
    nl = strchr(p, '\n');
    *nl = '\0';
    if (p == t) {   /* "# mbd-run CMD record N" */
      fputs("\"record\": ", f);
      str(f, p + 2);
      continue;
    }
    char *eq = strchr(p + 2, '=');
    *eq = '\0';
    fputs(", ", f);
    str(f, p + 2);
    fputs(": ", f);
    str(f, eq + 1);
  }
  fputs("}", f);
  free(t);
}

void cli_resume_init(cli_resume_csv *r, FILE *f, const char *cmd, const char *path)
{
  memset(r, 0, sizeof *r);
  r->f = f;
  r->cmd = cmd;
  r->path = path;
  cli_record_init(&r->rec, cmd);
}

int cli_resume_row(cli_resume_csv *r, char *line, size_t size)
{
  for (;;) {
    int got = cli_csv_line(r->f, line, size, r->cmd, r->path, &r->lineno);
    if (got <= 0) return got;
    if (!r->have_head) {   /* the column names; the record follows */
      snprintf(r->head, sizeof r->head, "%s", line);
      r->head_line = r->lineno;
      r->have_head = 1;
      continue;
    }
    if (!r->in_rows && line[0] == '#') {   /* the record, after the column names */
      int k = cli_record_parse_line(&r->rec, line);
      if (k == 1) {
        r->have_rec = 1;
      } else if (k < 0 || !r->have_rec) {
        char shown[200];
        cli_text_quote(line, shown, sizeof shown);
        cli_error("%s: --resume: %s:%ld: not a line of a %s record: '%s'", r->cmd, r->path, r->lineno, r->cmd, shown);
        return -1;
      }
      continue;
    }
    r->in_rows = 1;
    return 1;
  }
}

int cli_record_parse_line(cli_record *r, const char *line)
{
  char first[64];
  int len = snprintf(first, sizeof first, "# mbd-run %s record ", r->cmd);
  if (strncmp(line, first, (size_t)len) == 0) {
    char *end;
    long v = strtol(line + len, &end, 10);
    if (!*end && end != line + len && v >= 1 && v < 1000) {
      r->version = (int)v;
      return 1;
    }
  }
  if (strncmp(line, "# ", 2) != 0) return -1;
  const char *eq = strchr(line + 2, '=');
  if (!eq || eq == line + 2) return -1;
  char key[512];
  size_t klen = (size_t)(eq - line - 2);
  if (klen >= sizeof key) return -1;
  memcpy(key, line + 2, klen);
  key[klen] = '\0';
  put(r, key, eq + 1);
  return 0;
}

int cli_record_parse_text(cli_record *r, const char *text)
{
  char line[4200], cmd[16];
  const char *p = text;
  if (sscanf(p, "# mbd-run %15s record", cmd) != 1) return -1;
  cli_record_init(r, cmd);
  for (int first = 1; *p; first = 0) {
    size_t n = strcspn(p, "\n");
    if (n >= sizeof line) return -1;
    memcpy(line, p, n);
    line[n] = '\0';
    if (n && line[n - 1] == '\r') line[n - 1] = '\0';
    int k = cli_record_parse_line(r, line);
    if ((first && k != 1) || (!first && k != 0)) return -1;
    p += n;
    if (*p == '\n') p++;
  }
  return r->oom ? -1 : 0;
}

int cli_record_verify(const cli_record *r, char *msg, size_t size)
{
  char hex[65];
  size_t len;
  if (r->version != CLI_RECORD_VERSION) {
    snprintf(msg, size, "the record is of version %d (this mbd-run writes %d)", r->version, CLI_RECORD_VERSION);
    return -1;
  }
  if (r->n < 1 || strcmp(r->key[r->n - 1], "record_sha256") != 0) {
    snprintf(msg, size, "the record has no checksum (its last line is not record_sha256=...)");
    return -1;
  }
  cli_record body = *r;
  body.n = r->n - 1;
  char *t = lines(&body, &len);
  if (!t) {
    snprintf(msg, size, "out of memory");
    return -1;
  }
  mbd_sha256_hex(t, len, hex);
  free(t);
  if (strcmp(hex, r->val[r->n - 1]) != 0) {
    snprintf(msg, size, "the record was changed after it was written (record_sha256 does not match its lines)");
    return -1;
  }
  return 0;
}

/* the value of the i-th key of r in f: at the same place when both were
 * written in the same order (no search: linear in the parameters), else
 * the first of that name */
static const char *value_of(const cli_record *f, const cli_record *r, int i)
{
  if (i < f->n && strcmp(f->key[i], r->key[i]) == 0) return f->val[i];
  return lookup(f, r->key[i]);
}

int cli_record_compare(const cli_record *file, const cli_record *run, char *msg, size_t size)
{
  for (int i = 0; i < run->n; i++) {
    if (cli_record_is_note(run->key[i])) continue;
    const char *fv = value_of(file, run, i);
    if (!fv) {
      snprintf(msg, size, "%s is not in the file's record (this run: %s)", run->key[i], run->val[i]);
      return -1;
    }
    if (strcmp(fv, run->val[i]) != 0) {
      snprintf(msg, size, "%s = %s in the file, %s in this run", run->key[i], fv, run->val[i]);
      return -1;
    }
  }
  for (int i = 0; i < file->n; i++)
    if (!cli_record_is_note(file->key[i]) && !value_of(run, file, i)) {
      snprintf(msg, size, "the file's record has %s = %s, which this run does not have", file->key[i],
               file->val[i]);
      return -1;
    }
  return 0;
}

int cli_record_check(const cli_record *file, int have, const cli_record *run, const char *path)
{
  char msg[1200];
  if (!have) {
    cli_error("%s: --resume: %s: the file has no record of the run that wrote it (lines \"# key=value\" "
              "before the header; written by an older mbd-run?): it cannot be checked to be the same "
              "%s, and is left alone", run->cmd, path, run->cmd);
    return -1;
  }
  if (file->oom) {
    cli_error("out of memory");
    return -1;
  }
  if (cli_record_verify(file, msg, sizeof msg)) {
    cli_error("%s: --resume: %s: %s: not trusted, the file is left alone", run->cmd, path, msg);
    return -1;
  }
  if (cli_record_compare(file, run, msg, sizeof msg)) {
    cli_error("%s: --resume: %s: not the same %s: %s (the file is left alone)", run->cmd, path, run->cmd, msg);
    return -1;
  }
  return 0;
}
