/* mbd-run/cli.c — option parsing, loading, atomic files, JSON. */
#include "mbd-run/cli.h"

#include <errno.h>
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
  }
  return m;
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

int cli_file_open(cli_file *cf, const char *path)
{
  size_t n = strlen(path);
  int fd;
  memset(cf, 0, sizeof *cf);
  cf->path = strdup(path);
  cf->tmp = malloc(n + 16);
  if (!cf->path || !cf->tmp) {
    cli_error("out of memory");
    cli_file_abort(cf);
    return -1;
  }
  snprintf(cf->tmp, n + 16, "%s.tmp.XXXXXX", path);
  fd = mkstemp(cf->tmp);
  if (fd < 0) {
    cli_error("%s: cannot create a temporary file: %s", path, strerror(errno));
    free(cf->tmp);
    cf->tmp = NULL;
    cli_file_abort(cf);
    return -1;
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

int cli_file_commit(cli_file *cf)
{
  int bad = ferror(cf->f);
  if (fflush(cf->f) != 0) bad = 1;
  if (fsync(fileno(cf->f)) != 0) bad = 1;
  if (fclose(cf->f) != 0) bad = 1;
  cf->f = NULL;
  if (bad || rename(cf->tmp, cf->path) != 0) {
    cli_error("%s: cannot write: %s", cf->path, strerror(errno));
    cli_file_abort(cf);
    return -1;
  }
  free(cf->tmp);
  free(cf->path);
  cf->tmp = cf->path = NULL;
  return 0;
}

void cli_file_abort(cli_file *cf)
{
  if (cf->f) fclose(cf->f);
  if (cf->tmp) unlink(cf->tmp);
  free(cf->tmp);
  free(cf->path);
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
  (void)sig;
  cli_interrupted = 1;
}

void cli_catch_sigint(int rank0)
{
  struct sigaction sa;
  memset(&sa, 0, sizeof sa);
  sa.sa_handler = rank0 ? on_sigint : SIG_IGN;
  sigemptyset(&sa.sa_mask);
  sa.sa_flags = SA_RESETHAND;   /* a second SIGINT kills */
  sigaction(SIGINT, &sa, NULL);
}

int cli_csv_line(FILE *f, char *line, size_t size, const char *cmd, const char *path, long *lineno)
{
  size_t n;
  if (!fgets(line, (int)size, f)) return 0;
  n = strlen(line);
  ++*lineno;
  if (n == 0 || line[n - 1] != '\n') {
    cli_error("%s: --resume: %s:%ld: line too long or not terminated", cmd, path, *lineno);
    return -1;
  }
  line[n - 1] = '\0';
  return 1;
}

int cli_csv_split(char *line, char **fld, int max)
{
  int nf = 0;
  for (char *p = line;; p++) {
    if (nf == max) return max + 1;
    fld[nf++] = p;
    p = strchr(p, ',');
    if (!p) break;
    *p = '\0';
  }
  return nf;
}

const char *cli_impulse_unit(const mbd_contact *c) { return c->angular ? "N m s" : "N s"; }

void json_str(FILE *f, const char *s)
{
  fputc('"', f);
  for (; s && *s; s++) {
    unsigned char ch = (unsigned char)*s;
    if (ch == '"' || ch == '\\') fprintf(f, "\\%c", ch);
    else if (ch < 0x20) fprintf(f, "\\u%04x", ch);
    else fputc(ch, f);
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

void json_num(FILE *f, double x)
{
  if (isfinite(x)) fprintf(f, "%.17g", x);
  else fputs("null", f);
}
