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

/* --format is one of the space-separated words of formats (else a message:
 * bad usage). */
int cli_format_ok(const cli_opts *o, const char *cmd, const char *formats);

/* Parse "a,b,c" into exactly n finite numbers. */
int cli_parse_vec(const char *text, int n, double *v, const char *what);

/* Atomic output: write to PATH.tmp.XXXXXX in the same directory, rename on
 * commit, remove on abort.  Returns NULL (with a message) on failure. */
typedef struct cli_file {
  FILE *f;
  char *path, *tmp;
} cli_file;
int cli_file_open(cli_file *cf, const char *path);
int cli_file_commit(cli_file *cf);
void cli_file_abort(cli_file *cf);

/* 1 when the environment says the process was started by an MPI launcher
 * (mpirun/mpiexec: OMPI_COMM_WORLD_SIZE, PMI_SIZE, PMIX_RANK or PMI_RANK),
 * with *size the number of ranks it gives (-1 when none of them says) and
 * var the first variable found as NAME=VALUE; else 0.  size and var may be
 * NULL. */
int cli_mpi_launcher(long *size, char *var, size_t var_size);

/* SIGINT for the long runs (sweep, basin): cli_interrupted is set by the
 * handler, which cli_catch_sigint installs on rank 0 (on other MPI ranks
 * SIGINT is ignored: rank 0 tells them); a second SIGINT kills. */
extern volatile sig_atomic_t cli_interrupted;
void cli_catch_sigint(int rank0);

/* CSV reading for --resume: the next line of f without its newline (1), or
 * 0 at the end of the file, or -1 (with a message naming cmd, path and the
 * line) for a line that is too long or not terminated. */
int cli_csv_line(FILE *f, char *line, size_t size, const char *cmd, const char *path, long *lineno);
/* Split line at the commas in place: returns the number of fields (max + 1
 * when there are more than max). */
int cli_csv_split(char *line, char **fld, int max);

/* Unit of a contact's impulse: "N s", or "N m s" for a stop on a hinge (an
 * angle, mbd_contact.angular). */
const char *cli_impulse_unit(const mbd_contact *c);

/* JSON helpers */
void json_str(FILE *f, const char *s);
void json_num(FILE *f, double x);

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
int cmd_basin_mpi(void);   /* 1 when built with MPI (./configure --with-mpi) */

#endif
