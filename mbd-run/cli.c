/* mbd-run/cli.c — option parsing, loading, atomic files, JSON. */
#define _XOPEN_SOURCE 700   /* realpath, lstat, pthread_sigmask */
#define _DEFAULT_SOURCE
#include "mbd-run/cli.h"

#include "libmbd/tape/codegen.h"

#include <errno.h>
#include <fcntl.h>
#include <pthread.h>
#include <stdatomic.h>
#include <math.h>
#include <stdarg.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#ifndef MBD_MODELDIR
#define MBD_MODELDIR "/usr/local/share/libmbd/models"
#endif
#ifndef MBD_DEFAULT_MODEL   /* a file of the models directory, set by the build */
#error "MBD_DEFAULT_MODEL is not defined (see mbd-run/local.mk)"
#endif

void cli_error(const char *fmt, ...)
{
  va_list ap;
  fprintf(stderr, "mbd-run: ");
  va_start(ap, fmt);
  vfprintf(stderr, fmt, ap);
  va_end(ap);
  fprintf(stderr, "\n");
}

static int has_word(const char *list, const char *w)
{
  size_t n = strlen(w);
  for (const char *p = list; p && *p;) {
    while (*p == ' ') p++;
    const char *e = p;
    while (*e && *e != ' ') e++;
    if ((size_t)(e - p) == n && strncmp(p, w, n) == 0) return 1;
    p = e;
  }
  return 0;
}

static int parse_double(const char *s, double *v, const char *what)
{
  char *end;
  errno = 0;
  *v = strtod(s, &end);
  if (end == s || *end != '\0' || errno == ERANGE || !isfinite(*v)) {
    cli_error("%s: '%s' is not a finite number", what, s);
    return -1;
  }
  return 0;
}

static int parse_int(const char *s, int *v, int lo, int hi, const char *what)
{
  char *end;
  long x;
  errno = 0;
  x = strtol(s, &end, 10);
  if (end == s || *end != '\0' || errno == ERANGE || x < lo || x > hi) {
    cli_error("%s: '%s' is not an integer in [%d, %d]", what, s, lo, hi);
    return -1;
  }
  *v = (int)x;
  return 0;
}

int cli_parse(int argc, char **argv, const char *cmd, const char *allowed, cli_opts *o)
{
  memset(o, 0, sizeof *o);
  mbd_gait_opts_default(&o->gait);
  o->format = "text";
  o->steps = -1;
  o->tmax = 0.0;
  for (int i = 0; i < argc; i++) {
    const char *a = argv[i], *val = NULL;
    char name[64];
    if (strncmp(a, "--", 2) != 0 || a[2] == '\0') {
      if (a[0] == '-' && a[1] != '\0' && !(a[1] >= '0' && a[1] <= '9')) {
        cli_error("%s: unknown option '%s' (see mbd-run --help)", cmd, a);
        return -1;
      }
      if (o->model) {
        cli_error("%s: more than one model given ('%s' and '%s')", cmd, o->model, a);
        return -1;
      }
      o->model = a;
      continue;
    }
    const char *eq = strchr(a + 2, '=');
    size_t len = eq ? (size_t)(eq - a - 2) : strlen(a + 2);
    if (len >= sizeof name) len = sizeof name - 1;
    memcpy(name, a + 2, len);
    name[len] = '\0';
    /* --codegen MODE: every command that loads a model (issue 16) */
    if (strcmp(name, "codegen") == 0) {
      mbd_codegen_mode mode;
      if (eq) val = eq + 1;
      else if (i + 1 < argc) val = argv[++i];
      else {
        cli_error("%s: option '--codegen' needs a value", cmd);
        return -1;
      }
      if (mbd_codegen_mode_parse(val, &mode) != 0) {
        cli_error("%s: --codegen %s: expected one of: off auto on", cmd, val);
        return -1;
      }
      o->codegen = val;
      continue;
    }
    /* --reduce on|off: the reduced equations per holonomic mode, decided
     * when the model is compiled, which reads $MBD_REDUCE (reduce.c); set
     * here so that every command and every model it loads agree */
    if (strcmp(name, "reduce") == 0) {
      if (eq) val = eq + 1;
      else if (i + 1 < argc) val = argv[++i];
      else {
        cli_error("%s: option '--reduce' needs a value", cmd);
        return -1;
      }
      if (strcmp(val, "on") != 0 && strcmp(val, "off") != 0) {
        cli_error("%s: --reduce %s: expected one of: on off", cmd, val);
        return -1;
      }
      setenv("MBD_REDUCE", strcmp(val, "on") == 0 ? "1" : "0", 1);
      continue;
    }
    if (!has_word(allowed, name)) {
      cli_error("%s: unknown option '--%s' (see mbd-run --help)", cmd, name);
      return -1;
    }
    if (strcmp(name, "plot") == 0) {
      o->plot = 1;
      continue;
    }
    if (eq) val = eq + 1;
    else if (i + 1 < argc) val = argv[++i];
    else {
      cli_error("%s: option '--%s' needs a value", cmd, name);
      return -1;
    }
    if (strcmp(name, "set") == 0) {
      if (o->n_set >= CLI_MAX_SET) {
        cli_error("%s: at most %d --set options", cmd, CLI_MAX_SET);
        return -1;
      }
      /* name=value with a name and a value: "=1" or "gamma=" is bad usage
       * (an unknown name is found when the model is read: cli_load) */
      const char *veq = strchr(val, '=');
      if (!veq || veq == val || veq[1] == '\0' || strspn(veq + 1, " \t") == strlen(veq + 1)) {
        cli_error("%s: --set %s: expected name=value (a parameter name and a value)", cmd, val);
        return -1;
      }
      o->set[o->n_set++] = val;
    } else if (strcmp(name, "method") == 0) {
      o->have_method = 1;
      if (strcmp(val, "rk4") == 0) o->gait.sim.method = MBD_INTEG_RK4;
      else if (strcmp(val, "dopri") == 0 || strcmp(val, "dopri5") == 0) {
        o->gait.sim.method = MBD_INTEG_DOPRI5;
        if (o->gait.sim.dt == 1e-3) o->gait.sim.dt = 1e-3;
      } else {
        cli_error("%s: --method %s: expected rk4 or dopri", cmd, val);
        return -1;
      }
    } else if (strcmp(name, "dt") == 0) {
      o->have_dt = 1;
      if (parse_double(val, &o->gait.sim.dt, "--dt")) return -1;
      /* a step that can finish: RK4 at 1e-6 s takes seconds per step of a
       * walker (and a 10 s timeout 1e7 steps); below that it never ends in
       * practice, and dopri refuses a first step below its hmin */
      if (!(o->gait.sim.dt >= CLI_DT_MIN) || o->gait.sim.dt > 1.0) {
        cli_error("%s: --dt %s: expected %g <= dt <= 1", cmd, val, CLI_DT_MIN);
        return -1;
      }
    } else if (strcmp(name, "tol") == 0) {
      double t;
      if (parse_double(val, &t, "--tol")) return -1;
      if (!(t >= 1e-15 && t <= 1e-2)) {
        cli_error("%s: --tol %s: expected 1e-15 <= tol <= 1e-2", cmd, val);
        return -1;
      }
      o->gait.sim.rtol = o->gait.sim.atol = t;
    } else if (strcmp(name, "steps") == 0) {
      /* at least one step: there is no "no limit" (the output would grow
       * without bound) */
      if (parse_int(val, &o->steps, 1, CLI_MAX_STEPS, "--steps")) return -1;
    } else if (strcmp(name, "tmax") == 0) {
      if (parse_double(val, &o->tmax, "--tmax")) return -1;
      if (!(o->tmax > 0.0)) {
        cli_error("%s: --tmax must be positive", cmd);
        return -1;
      }
    } else if (strcmp(name, "out") == 0) {
      o->out = val;
    } else if (strcmp(name, "format") == 0) {
      if (strcmp(val, "text") && strcmp(val, "json") && strcmp(val, "csv")) {
        cli_error("%s: --format %s: expected text, json or csv", cmd, val);
        return -1;
      }
      o->format = val;
    } else if (strcmp(name, "guess") == 0 || strcmp(name, "at") == 0) {
      o->vec = val;
      o->have_vec = 1;
    } else if (strcmp(name, "jacobian") == 0) {
      if (strcmp(val, "exact") == 0) o->gait.jac = MBD_JAC_EXACT;
      else if (strcmp(val, "forward") == 0) o->gait.jac = MBD_JAC_FORWARD;
      else if (strcmp(val, "central") == 0) o->gait.jac = MBD_JAC_CENTRAL;
      else {
        cli_error("%s: --jacobian %s: expected exact, forward or central", cmd, val);
        return -1;
      }
    } else if (strcmp(name, "map-steps") == 0) {
      if (parse_int(val, &o->gait.map_steps, 1, 64, "--map-steps")) return -1;
    } else if (strcmp(name, "param") == 0) {
      o->param = val;
    } else if (strcmp(name, "from") == 0) {
      if (parse_double(val, &o->from, "--from")) return -1;
      o->have_from = 1;
    } else if (strcmp(name, "to") == 0) {
      if (parse_double(val, &o->to, "--to")) return -1;
      o->have_to = 1;
    } else if (strcmp(name, "points") == 0) {
      if (parse_int(val, &o->points, 1, 100000, "--points")) return -1;
    } else if (strcmp(name, "fp-tol") == 0) {
      if (parse_double(val, &o->gait.fp_tol, "--fp-tol")) return -1;
      if (!(o->gait.fp_tol > 0.0 && o->gait.fp_tol <= 1.0)) {
        cli_error("%s: --fp-tol %s: expected 0 < fp-tol <= 1", cmd, val);
        return -1;
      }
    } else if (strcmp(name, "max-iter") == 0) {
      if (parse_int(val, &o->gait.max_iter, 1, 1000, "--max-iter")) return -1;
    } else {
      cli_error("%s: option '--%s' is not handled", cmd, name);
      return -1;
    }
  }
  return 0;
}

const char *cli_model_path(const cli_opts *o)
{
  static char buf[4096];
  const char *dirs[3];
  if (o->model) return o->model;
  dirs[0] = getenv("MBD_MODEL_DIR");
  dirs[1] = MBD_MODELDIR;
#ifdef MBD_SRC_MODELDIR
  dirs[2] = MBD_SRC_MODELDIR;
#else
  dirs[2] = NULL;
#endif
  for (int i = 0; i < 3; i++) {
    if (!dirs[i]) continue;
    snprintf(buf, sizeof buf, "%s/%s", dirs[i], MBD_DEFAULT_MODEL);
    if (access(buf, R_OK) == 0) return buf;
  }
  snprintf(buf, sizeof buf, "%s/%s", MBD_MODELDIR, MBD_DEFAULT_MODEL);
  return buf;
}

int cli_format_ok(const cli_opts *o, const char *cmd, const char *formats)
{
  if (has_word(formats, o->format)) return 0;
  cli_error("%s: --format %s: expected one of: %s", cmd, o->format, formats);
  return -1;
}

mbd_model *cli_load_as(const cli_opts *o, const char *json_cmd, int *status)
{
  mbd_err err;
  mbd_model *m = NULL;
  /* the stages of mbd_model_load, to tell a bad --set (usage) from a bad
   * model file */
  mbd_spec *s = mbd_xml_load(cli_model_path(o), &err);
  *status = 1;
  if (s && mbd_spec_apply_sets(s, (size_t)o->n_set, o->set, &err) != MBD_OK) *status = 2;
  else if (s) m = mbd_compile(s, &err);
  mbd_spec_free(s);
  if (!m) {
    cli_error("%s", err.msg);
    if (json_cmd) cli_json_error(json_cmd, err.code, err.msg);
    return NULL;
  }
  if (cli_codegen(o, m, json_cmd) != 0) {
    mbd_model_free(m);
    *status = 1;
    return NULL;
  }
  return m;
}

/* Expected evaluations of the dynamics for --codegen auto: a step map is
 * about 1500 of them (RK4 dt 1e-3: 4 a step over ~0.4 s; dopri at 1e-12
 * about as many), a command runs --steps maps (default 30) at each of
 * --points points. */
static double expected_evals(const cli_opts *o)
{
  double maps = o->steps > 0 ? o->steps : 30;
  if (o->points > 0) maps *= o->points;
  return 1500.0 * maps;
}

int cli_codegen(const cli_opts *o, mbd_model *m, const char *json_cmd)
{
  mbd_codegen_mode mode = mbd_codegen_mode_env(MBD_CODEGEN_AUTO);
  mbd_err err;
  int used = 0, rc;
  if (o->codegen) mbd_codegen_mode_parse(o->codegen, &mode);
  memset(&err, 0, sizeof err);
  rc = mbd_model_codegen(m, mode, expected_evals(o), &used, NULL, &err);
  if (rc != MBD_OK) {
    cli_error("--codegen on: %s", err.msg);
    if (json_cmd) cli_json_error(json_cmd, rc, err.msg);
    return -1;
  }
  if (mode == MBD_CODEGEN_AUTO && err.code < 0)
    fprintf(stderr, "mbd-run: note: --codegen auto: %s; the interpreter runs the model\n", err.msg);
  return 0;
}

mbd_model *cli_load_status(const cli_opts *o, int *status) { return cli_load_as(o, NULL, status); }

mbd_model *cli_load(const cli_opts *o)
{
  int status;
  return cli_load_status(o, &status);
}

int cli_parse_vec(const char *text, int n, double *v, const char *what)
{
  const char *p = text;
  for (int i = 0; i < n; i++) {
    char *end;
    errno = 0;
    v[i] = strtod(p, &end);
    if (end == p || errno == ERANGE || !isfinite(v[i])) {
      cli_error("%s '%s': component %d is not a finite number", what, text, i + 1);
      return -1;
    }
    p = end;
    while (*p == ' ') p++;
    if (i < n - 1) {
      if (*p != ',') {
        cli_error("%s '%s': expected %d comma-separated numbers", what, text, n);
        return -1;
      }
      p++;
    }
  }
  if (*p != '\0') {
    cli_error("%s '%s': expected %d comma-separated numbers", what, text, n);
    return -1;
  }
  return 0;
}

int cli_start_point(const cli_opts *o, const mbd_model *m, mbd_gait *g, int use_guess, const char *what,
                    double *v, mbd_err *err)
{
  int nv = mbd_gait_nv(g);
  if (o->have_vec) return cli_parse_vec(o->vec, nv, v, what) ? 2 : 0;
  if (use_guess && m->section.has_guess) {
    memcpy(v, m->section.guess, (size_t)nv * sizeof(double));
    return 0;
  }
  return mbd_gait_initial_v(g, v, err);
}

/* ---- output files ----
 *
 * The temporary files being written are listed here so that a fatal signal
 * (SIGINT, SIGTERM, SIGHUP, SIGQUIT, SIGPIPE) removes them before the
 * process dies: unlink() is async-signal-safe and the slots are lock-free
 * atomics, so the handler may run on any thread at any time. */
#define CLI_MAX_TMP 16
static _Atomic(char *) tmp_live[CLI_MAX_TMP];
static const int fatal_sigs[] = {SIGINT, SIGTERM, SIGHUP, SIGQUIT, SIGPIPE};

static void remove_tmps(void)
{
  for (int i = 0; i < CLI_MAX_TMP; i++) {
    char *p = atomic_load(&tmp_live[i]);
    if (p) unlink(p);
  }
}

/* remove the temporary files, then die of sig as if it had not been caught */
static void die_of(int sig)
{
  remove_tmps();
  signal(sig, SIG_DFL);
  raise(sig);   /* blocked while in the handler: delivered when it returns */
}

static void on_fatal(int sig) { die_of(sig); }

/* the cleanup handler for every fatal signal still at its default action
 * (an ignored signal, e.g. under nohup, stays ignored; cli_catch_sigint's
 * handler stays and calls die_of itself) */
static void catch_fatal(void)
{
  static int done;
  if (done) return;
  done = 1;
  for (size_t i = 0; i < sizeof fatal_sigs / sizeof fatal_sigs[0]; i++) {
    struct sigaction old, sa;
    if (sigaction(fatal_sigs[i], NULL, &old) != 0 || old.sa_handler != SIG_DFL) continue;
    memset(&sa, 0, sizeof sa);
    sa.sa_handler = on_fatal;
    sigemptyset(&sa.sa_mask);
    sigaction(fatal_sigs[i], &sa, NULL);
  }
}

static int tmp_register(char *tmp)
{
  for (int i = 0; i < CLI_MAX_TMP; i++) {
    char *expect = NULL;
    if (atomic_compare_exchange_strong(&tmp_live[i], &expect, tmp)) return 0;
  }
  return -1;
}

static void tmp_unregister(const char *tmp)
{
  for (int i = 0; i < CLI_MAX_TMP && tmp; i++) {
    char *p = (char *)tmp;
    if (atomic_compare_exchange_strong(&tmp_live[i], &p, NULL)) return;
  }
}

static const char *file_kind(mode_t mode)
{
  if (S_ISDIR(mode)) return "a directory";
  if (S_ISBLK(mode)) return "a block device";
  if (S_ISSOCK(mode)) return "a socket";
  return "not a regular file";
}

int cli_file_open(cli_file *cf, const char *path)
{
  struct stat st;
  char *real = NULL;
  const char *target = path;
  size_t n;
  int fd;
  memset(cf, 0, sizeof *cf);
  /* a symbolic link is followed (the file it names is written, the link
   * stays); a dangling one is refused */
  if (lstat(path, &st) == 0 && S_ISLNK(st.st_mode)) {
    if (!(real = realpath(path, NULL))) {
      cli_error("%s: a symbolic link that does not lead to a file (%s): not written", path, strerror(errno));
      return -1;
    }
    target = real;
  }
  if (stat(target, &st) == 0 && !S_ISREG(st.st_mode)) {
    /* a character device (/dev/null, a terminal) or a FIFO is written
     * through, never replaced; anything else is refused */
    if (!S_ISCHR(st.st_mode) && !S_ISFIFO(st.st_mode)) {
      cli_error("%s: %s: not written", path, file_kind(st.st_mode));
      free(real);
      return -1;
    }
    fd = open(target, O_WRONLY | O_NOCTTY);
    cf->path = strdup(path);
    if (fd < 0 || !cf->path || !(cf->f = fdopen(fd, "w"))) {
      cli_error("%s: %s", path, fd < 0 || cf->path ? strerror(errno) : "out of memory");
      if (fd >= 0) close(fd);
      free(real);
      cli_file_abort(cf);
      return -1;
    }
    cf->direct = 1;
    free(real);
    return 0;
  }
  n = strlen(target);
  cf->path = strdup(path);
  cf->dest = strdup(target);
  cf->tmp = malloc(n + 16);
  free(real);
  if (!cf->path || !cf->dest || !cf->tmp) {
    cli_error("out of memory");
    cli_file_abort(cf);
    return -1;
  }
  snprintf(cf->tmp, n + 16, "%s.tmp.XXXXXX", cf->dest);
  catch_fatal();
  {
    /* no fatal signal between the file's creation and its registration */
    sigset_t all, old;
    sigfillset(&all);
    pthread_sigmask(SIG_BLOCK, &all, &old);
    fd = mkstemp(cf->tmp);
    int reg = fd >= 0 ? tmp_register(cf->tmp) : 0;
    int e = errno;
    pthread_sigmask(SIG_SETMASK, &old, NULL);
    errno = e;
    if (fd < 0) {
      cli_error("%s: cannot create a temporary file: %s", path, strerror(errno));
      free(cf->tmp);
      cf->tmp = NULL;
      cli_file_abort(cf);
      return -1;
    }
    if (reg) {
      close(fd);
      cli_error("%s: more than %d output files open at once", path, CLI_MAX_TMP);
      cli_file_abort(cf);
      return -1;
    }
  }
  {
    /* mkstemp makes the file 0600; the result should look like any file
     * this user creates (0666 minus the umask) */
    mode_t um = umask(0);
    umask(um);
    if (fchmod(fd, 0666 & ~um) != 0) { /* keep 0600: not fatal */ }
  }
  cf->f = fdopen(fd, "w");
  if (!cf->f) {
    close(fd);
    cli_error("%s: %s", path, strerror(errno));
    cli_file_abort(cf);
    return -1;
  }
  return 0;
}

int cli_file_check(const char *path)
{
  cli_file cf;
  struct stat st;
  /* a device or FIFO: only that it can be opened for writing (opening a
   * FIFO here would wait for its reader) */
  if (stat(path, &st) == 0 && (S_ISCHR(st.st_mode) || S_ISFIFO(st.st_mode))) {
    if (access(path, W_OK) != 0) {
      cli_error("%s: %s", path, strerror(errno));
      return -1;
    }
    return 0;
  }
  if (cli_file_open(&cf, path)) return -1;
  cli_file_abort(&cf);
  return 0;
}

int cli_file_commit(cli_file *cf)
{
  int bad = ferror(cf->f), e = 0;
  if (fflush(cf->f) != 0) bad = 1, e = errno;
  if (!cf->direct && fsync(fileno(cf->f)) != 0) bad = 1, e = e ? e : errno;
  if (fclose(cf->f) != 0) bad = 1, e = e ? e : errno;
  cf->f = NULL;
  if (!bad && !cf->direct && rename(cf->tmp, cf->dest) != 0) bad = 1, e = errno;
  if (bad) {
    cli_error("%s: cannot write: %s", cf->path, e ? strerror(e) : "write error");
    cli_file_abort(cf);
    return -1;
  }
  tmp_unregister(cf->tmp);
  free(cf->tmp);
  free(cf->path);
  free(cf->dest);
  memset(cf, 0, sizeof *cf);
  return 0;
}

void cli_file_abort(cli_file *cf)
{
  if (cf->f) fclose(cf->f);
  if (cf->tmp) {
    unlink(cf->tmp);
    tmp_unregister(cf->tmp);
  }
  free(cf->tmp);
  free(cf->path);
  free(cf->dest);
  memset(cf, 0, sizeof *cf);
}

int cli_mpi_launcher(long *size, char *var, size_t var_size)
{
  /* the variables Open MPI (mpirun, prterun), PMIx and MPICH's hydra set
   * in every process they start; the first two give the number of ranks */
  static const char *const vars[] = {"OMPI_COMM_WORLD_SIZE", "PMI_SIZE", "PMIX_RANK", "PMI_RANK"};
  int found = 0;
  if (size) *size = -1;
  if (var && var_size) var[0] = '\0';
  for (size_t i = 0; i < sizeof vars / sizeof vars[0]; i++) {
    const char *v = getenv(vars[i]);
    if (!v) continue;
    if (!found && var && var_size) snprintf(var, var_size, "%s=%s", vars[i], v);
    found = 1;
    if (size && i < 2 && *size < 0) {
      char *end;
      long n = strtol(v, &end, 10);
      if (end != v && *end == '\0' && n >= 1) *size = n;
    }
  }
  return found;
}

volatile sig_atomic_t cli_interrupted;

static void on_sigint(int sig)
{
  if (cli_interrupted) die_of(sig);   /* the second SIGINT: the temporary files go, then the process */
  cli_interrupted = 1;
}

void cli_catch_sigint(int rank0)
{
  struct sigaction sa;
  memset(&sa, 0, sizeof sa);
  sa.sa_handler = rank0 ? on_sigint : SIG_IGN;
  sigemptyset(&sa.sa_mask);
  sigaction(SIGINT, &sa, NULL);
  catch_fatal();   /* SIGTERM and the others remove the temporary files */
}

/* ---- CSV (RFC 4180: a field with a comma, a quote or a line break is
 * quoted, quotes doubled; lines end in LF, CRLF is read too) ---- */

void cli_csv_field(FILE *f, const char *s)
{
  if (!s) s = "";
  if (!s[strcspn(s, ",\"\r\n")]) {
    fputs(s, f);
    return;
  }
  fputc('"', f);
  for (; *s; s++) {
    if (*s == '"') fputc('"', f);
    fputc(*s, f);
  }
  fputc('"', f);
}

int cli_csv_line(FILE *f, char *line, size_t size, const char *cmd, const char *path, long *lineno)
{
  size_t len = 0;
  int quoted = 0;
  for (;;) {
    size_t n;
    if (!fgets(line + len, (int)(size - len), f)) {
      if (len == 0) return 0;
      cli_error("%s: --resume: %s:%ld: a quoted field is not closed", cmd, path, *lineno);
      return -1;
    }
    n = strlen(line + len);
    ++*lineno;
    if (n == 0 || line[len + n - 1] != '\n') {
      cli_error("%s: --resume: %s:%ld: line too long or not terminated", cmd, path, *lineno);
      return -1;
    }
    n--;
    if (n > 0 && line[len + n - 1] == '\r') n--;   /* CRLF */
    if (len == 0 && line[0] == '#') {   /* a comment line (the run's record): no fields, no quotes */
      line[n] = '\0';
      return 1;
    }
    for (size_t i = len; i < len + n; i++) quoted ^= line[i] == '"';
    len += n;
    line[len] = '\0';
    if (!quoted) return 1;
    if (len + 2 >= size) {
      cli_error("%s: --resume: %s:%ld: line too long or not terminated", cmd, path, *lineno);
      return -1;
    }
    line[len++] = '\n';   /* a line break inside quotes: part of the field */
    line[len] = '\0';
  }
}

int cli_csv_split(char *line, char **fld, int max)
{
  int nf = 0;
  char *p = line;
  for (;;) {
    if (nf == max) return max + 1;
    if (*p == '"') {   /* quoted: unquote in place */
      char *w = p;
      fld[nf++] = w;
      for (p++;; p++) {
        if (*p == '\0') return -1;
        if (*p == '"') {
          if (p[1] != '"') break;
          p++;
        }
        *w++ = *p;
      }
      p++;
      if (*p != ',' && *p != '\0') return -1;   /* text after the closing quote */
      int last = *p == '\0';
      *w = '\0';
      if (last) break;
      p++;
      continue;
    }
    fld[nf++] = p;
    p = strchr(p, ',');
    if (!p) break;
    *p++ = '\0';
  }
  return nf;
}

const char *cli_impulse_unit(const mbd_contact *c) { return c->angular ? "N m s" : "N s"; }

void cli_text_quote(const char *s, char *buf, size_t size)
{
  size_t k = 0;
  for (; s && *s && k + 5 < size; s++) {
    unsigned char ch = (unsigned char)*s;
    if (ch < 0x20 || ch == 0x7f) k += (size_t)snprintf(buf + k, size - k, "\\x%02x", ch);
    else buf[k++] = (char)ch;
  }
  if (s && *s && k + 4 < size) {
    memcpy(buf + k, "...", 3);
    k += 3;
  }
  buf[k] = '\0';
}

static void json_esc(FILE *f, const char *s, int script)
{
  fputc('"', f);
  for (; s && *s; s++) {
    unsigned char ch = (unsigned char)*s;
    if (ch == '"' || ch == '\\') fprintf(f, "\\%c", ch);
    else if (ch < 0x20 || ch == 0x7f) fprintf(f, "\\u%04x", ch);
    else if (script && (ch == '<' || ch == '>' || ch == '&')) fprintf(f, "\\u%04x", ch);
    else if (script && ch == 0xe2 && (unsigned char)s[1] == 0x80 &&
             ((unsigned char)s[2] == 0xa8 || (unsigned char)s[2] == 0xa9)) {
      fprintf(f, "\\u%04x", 0x2028 + ((unsigned char)s[2] - 0xa8));   /* U+2028, U+2029 */
      s += 2;
    } else fputc(ch, f);
  }
  fputc('"', f);
}

void cli_json_error(const char *cmd, int code, const char *msg)
{
  printf("{\"command\": ");
  json_str(stdout, cmd);
  printf(", \"error\": ");
  json_str(stdout, msg);
  printf(", \"code\": %d, \"code_name\": ", code);
  json_str(stdout, mbd_strerror(code));
  printf("}\n");
  fflush(stdout);
}

void json_str(FILE *f, const char *s) { json_esc(f, s, 0); }

void json_vec(FILE *f, const double *v, int n)
{
  fprintf(f, "[");
  for (int i = 0; i < n; i++) {
    fprintf(f, "%s", i ? ", " : "");
    json_num(f, v[i]);
  }
  fprintf(f, "]");
}

void json_independent(FILE *f, const mbd_model *m)
{
  char nb[160];
  fprintf(f, "\"independent\": [");
  for (int i = 0; i < m->section.n_indep; i++) {
    fprintf(f, "%s", i ? ", " : "");
    json_str(f, mbd_model_state_name(m, m->section.indep[i], nb, sizeof nb));
  }
  fprintf(f, "]");
}

void json_str_script(FILE *f, const char *s) { json_esc(f, s, 1); }

void json_num(FILE *f, double x)
{
  if (isfinite(x)) fprintf(f, "%.17g", x);
  else fputs("null", f);
}

const char *cli_need_text(double r, char *buf, size_t size)
{
  if (r == INFINITY) snprintf(buf, size, "unbounded");
  else snprintf(buf, size, "%.6g", r);
  return buf;
}

void cli_json_need(FILE *f, double r)
{
  if (r == INFINITY) fputs("\"unbounded\"", f);
  else json_num(f, r);
}

void cli_json_friction(FILE *f, const mbd_model *m, int c, const mbd_friction_need *n)
{
  fputs("{\"contact\": ", f);
  json_str(f, m->contacts[c].name);
  if (n->has_stance) {
    fputs(", \"stance\": ", f);
    cli_json_need(f, n->stance);
    fputs(", \"t_stance\": ", f);
    json_num(f, n->t_stance);
  }
  if (n->has_impact) {
    fputs(", \"impact\": ", f);
    cli_json_need(f, n->impact);
    fputs(", \"t_impact\": ", f);
    json_num(f, n->t_impact);
  }
  fputs(", \"mu\": ", f);
  json_num(f, n->mu);
  fputc('}', f);
}
