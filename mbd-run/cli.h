/* mbd-run/cli.h — shared pieces of the command-line program: option
 * parsing, model loading, number lists, atomic output files, JSON. */
#ifndef MBD_RUN_CLI_H
#define MBD_RUN_CLI_H

#include <signal.h>
#include <stdio.h>

#include "libmbd/mbd.h"

#define CLI_MAX_SET 64
#define CLI_MAX_STEPS 1000000   /* --steps: 1 ... CLI_MAX_STEPS */
#define CLI_DT_MIN 1e-6         /* --dt: CLI_DT_MIN ... 1 */

typedef struct cli_opts {
  const char *model;               /* path */
  const char *set[CLI_MAX_SET];    /* name=value overrides */
  int n_set;
  mbd_gait_opts gait;              /* includes the simulation options */
  int have_method, have_dt;        /* --method / --dt given */
  const char *out;                 /* output file */
  const char *format;              /* "text" (default), "json", "csv" */
  int steps;                       /* simulate / analysis steps */
  double tmax;
  const char *vec;                 /* --guess / --at text */
  int have_vec;
  int plot;
  const char *param;               /* sweep: parameter name */
  double from, to;
  int points;
  int have_from, have_to;
  const char *codegen;             /* --codegen off|auto|on (NULL: $MBD_CODEGEN, else auto) */
} cli_opts;

/* Parse options after the subcommand; positional argument = model.  Unknown
 * options are errors.  `allowed` lists the option names this subcommand takes
 * (without dashes, space separated). */
int cli_parse(int argc, char **argv, const char *cmd, const char *allowed, cli_opts *o);

/* The model path given, or the bundled default model (MBD_DEFAULT_MODEL). */
const char *cli_model_path(const cli_opts *o);

/* Load and compile; prints the error and returns NULL on failure.
 * cli_load_status also says why: *status = 2 when a --set names no
 * parameter of the model (bad usage), 1 for an error in the model. */
mbd_model *cli_load(const cli_opts *o);
mbd_model *cli_load_status(const cli_opts *o, int *status);
/* As cli_load_status; with json_cmd (not NULL) the error also as
 * cli_json_error. */
mbd_model *cli_load_as(const cli_opts *o, const char *json_cmd, int *status);

/* Generated code for m as --codegen (or $MBD_CODEGEN, default auto) asks:
 * auto compiles when the expected work pays for it and runs the interpreter
 * with a one-line note when compiling fails; on fails with the message
 * (returns -1, also as cli_json_error with json_cmd).  Called by cli_load*. */
int cli_codegen(const cli_opts *o, mbd_model *m, const char *json_cmd);

/* --format is one of the space-separated words of formats (else a message:
 * bad usage). */
int cli_format_ok(const cli_opts *o, const char *cmd, const char *formats);

/* Parse "a,b,c" into exactly n finite numbers. */
int cli_parse_vec(const char *text, int n, double *v, const char *what);

/* The section point a search starts from, v[mbd_gait_nv(g)]: --guess or --at
 * (o->vec, named what in a message), else, with use_guess, the model's
 * <section guess> (for the paper's walker its {0.15, -1, -1}), else the
 * section point of its <initial> state.  0; 2 for a bad vector (said);
 * < 0 with err set. */
int cli_start_point(const cli_opts *o, const mbd_model *m, mbd_gait *g, int use_guess, const char *what,
                    double *v, mbd_err *err);

/* Output files.  A regular file (or a new one) is written atomically: to
 * PATH.tmp.XXXXXX in the same directory, renamed over PATH on commit,
 * removed on abort and when a fatal signal (SIGINT, SIGTERM, SIGHUP,
 * SIGQUIT, SIGPIPE) ends the process.  A symbolic link is followed (the file
 * it leads to is written; the link stays), a dangling one is refused.  A
 * character device (/dev/null, /dev/full, a terminal) or a FIFO is written
 * through (no temporary file, no rename; commit reports a write error such
 * as ENOSPC); a directory, a block device or a socket is refused.  open
 * returns -1 with a message on failure. */
typedef struct cli_file {
  FILE *f;
  char *path;   /* as given (for messages) */
  char *dest;   /* the file renamed over: PATH with its symbolic links resolved */
  char *tmp;    /* the temporary file; NULL when written through */
  int direct;   /* written through (a device or a FIFO) */
} cli_file;
int cli_file_open(cli_file *cf, const char *path);
int cli_file_commit(cli_file *cf);
void cli_file_abort(cli_file *cf);
/* Before the work: can PATH be written as cli_file_open would?  (A regular
 * target: a temporary file is created and removed again; a device or FIFO:
 * write permission.)  -1 with a message if not. */
int cli_file_check(const char *path);

/* 1 when the environment says the process was started by an MPI launcher
 * (mpirun/mpiexec: OMPI_COMM_WORLD_SIZE, PMI_SIZE, PMIX_RANK or PMI_RANK),
 * with *size the number of ranks it gives (-1 when none of them says) and
 * var the first variable found as NAME=VALUE; else 0.  size and var may be
 * NULL. */
int cli_mpi_launcher(long *size, char *var, size_t var_size);

/* SIGINT for the long runs (sweep, basin, mfpt, gsn): cli_interrupted is set by the
 * handler, which cli_catch_sigint installs on rank 0 (on other MPI ranks
 * SIGINT is ignored: rank 0 tells them); a second SIGINT removes the
 * temporary files and kills. */
extern volatile sig_atomic_t cli_interrupted;
void cli_catch_sigint(int rank0);

/* CSV, RFC 4180: cli_csv_field writes one field, quoted ("...", quotes
 * doubled) when it holds a comma, a quote or a line break.
 * cli_csv_line reads the next record of f for --resume: 1 with the record
 * in line (without its line end; CRLF or LF; a line break inside quotes
 * kept as LF; a line that begins with '#' is returned whole, its quotes
 * not interpreted), 0 at the end of the file, or -1 (with a message naming cmd,
 * path and the line) for a line that is too long or not terminated or an
 * unclosed quote.  cli_csv_split splits a record at the commas outside
 * quotes, in place, unquoting: the number of fields (max + 1 when there are
 * more than max), -1 for text after a closing quote. */
void cli_csv_field(FILE *f, const char *s);
int cli_csv_line(FILE *f, char *line, size_t size, const char *cmd, const char *path, long *lineno);
int cli_csv_split(char *line, char **fld, int max);
/* s for a message: control characters as \xHH, cut to size with "..." */
void cli_text_quote(const char *s, char *buf, size_t size);

/* Unit of a contact's impulse: "N s", or "N m s" for a stop on a hinge (an
 * angle, mbd_contact.angular). */
const char *cli_impulse_unit(const mbd_contact *c);

/* JSON helpers */
void json_str(FILE *f, const char *s);
/* a JSON string that may stand inside an HTML <script>: also <, >, & and
 * U+2028/U+2029 as \u escapes (no "</script>", "<!--" or line break) */
void json_str_script(FILE *f, const char *s);
void json_num(FILE *f, double x);
/* [v0, v1, ...] as JSON numbers */
void json_vec(FILE *f, const double *v, int n);
/* "independent": [names of the section's independent variables] */
void json_independent(FILE *f, const mbd_model *m);

/* Friction need (mbd_sim_friction): a ratio as text ("0.1834", "unbounded"
 * for INFINITY) into buf; as JSON (a number or the string "unbounded"); and
 * one contact's record as a JSON object {"contact", "stance", "t_stance",
 * "impact", "t_impact", "mu"} (the fields it has; mu null without one). */
const char *cli_need_text(double r, char *buf, size_t size);
void cli_json_need(FILE *f, double r);
void cli_json_friction(FILE *f, const mbd_model *m, int c, const mbd_friction_need *n);

void cli_error(const char *fmt, ...)
#if defined(__GNUC__)
    __attribute__((format(printf, 1, 2)))
#endif
    ;

/* A failure as a JSON object on stdout (with --format json; the message goes
 * to stderr as well, by cli_error):
 * {"command": cmd, "error": msg, "code": code, "code_name": mbd_strerror(code)} */
void cli_json_error(const char *cmd, int code, const char *msg);

/* Human-readable report of a fixed point / stability result (r->fixed: the
 * verdict, else the eigenvalues at a point that is not a fixed point). */
void cli_report_fixedpoint(const mbd_model *m, const double *v, const mbd_fp_result *r, int nv);
/* The JSON fields of a fixed point / stability result, without the braces:
 * "independent", "fixed_point" (with_iter) or "at", "is_fixed_point",
 * "section_difference", "section_variable", ["converged", "iterations",
 * "history"], "residual", "eigenvalues", "jacobian", "max_abs_eigenvalue",
 * "stable", "step_period", "step_length", "speed". */
void cli_json_fixedpoint(const mbd_model *m, const double *v, const mbd_fp_result *r, int nv,
                         const mbd_fp_iter *its, int n_its, int with_iter);

int cmd_info(int argc, char **argv);
int cmd_simulate(int argc, char **argv);
int cmd_fixedpoint(int argc, char **argv);
int cmd_stability(int argc, char **argv);
int cmd_analyse(int argc, char **argv);
int cmd_sweep(int argc, char **argv);
int cmd_basin(int argc, char **argv);
int cmd_linearize(int argc, char **argv);
int cmd_basin_mpi(void);   /* 1 when built with MPI (./configure --with-mpi) */
int cmd_rerun(int argc, char **argv);   /* cmd_rerun.c */
int cmd_gsn(int argc, char **argv);     /* cmd_gsn.c */
int cmd_mfpt(int argc, char **argv);    /* cmd_mfpt.c */

#endif
