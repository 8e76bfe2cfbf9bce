/* mbd-run/record.h — the record of a run (its provenance), written into
 * every output file: the libmbd version and build features, the model's
 * name, file and SHA-256 (libmbd/prov/prov.h), every parameter value in
 * effect, the command line and every setting that decides a number (the
 * integrator, the Newton and Jacobian settings, the start, the grid, ...),
 * the settings that decide none (threads, MPI ranks) and the time (UTC, ISO
 * 8601; SOURCE_DATE_EPOCH when set).
 *
 * The record's text is "# mbd-run CMD record 2" and then one "# key=value"
 * line per key; its last two keys are output (the file's name as rerun
 * finds it: the base name of the path, "-" for standard output) and
 * record_sha256, the SHA-256 of the lines before it (each with its LF), so
 * that an edited record is found.  Keys are unique; a value is printable
 * text (control characters as \xHH) of at most 2047 bytes.  A CSV file
 * begins with the text; JSON has it as "provenance": {"record": "mbd-run CMD
 * record 2", "key": "value", ...}; SVG as <metadata id="mbd-run-record">,
 * PNG as a tEXt chunk "mbd-run-record", PDF as the custom metadata
 * MbdRunRecord and HTML as a <script type="application/json"
 * id="mbd-run-record"> (see plot.c, cmd_animate.c, cmd_rerun.c).
 *
 * --resume (basin, sweep, gsn) compares a file's record with the run's key by
 * key, except the notes (cli_record_is_note: the keys that decide no number),
 * and refuses a file whose checksum does not match. */
#ifndef MBD_RUN_RECORD_H
#define MBD_RUN_RECORD_H

#include <stddef.h>
#include <stdint.h>
#include <stdio.h>

#include "libmbd/mbd.h"

#define CLI_RECORD_VERSION 2

typedef struct cli_record {
  char cmd[16];
  int version;   /* of a record read back: the N of "record N" */
  int n, cap;
  char **key, **val;
  int oom;
} cli_record;

/* main: the command line (argv[1..]), recorded as "command" by every run */
void cli_record_argv(int argc, char **argv);
/* argv[0] as main got it (rerun starts the program again), NULL before */
const char *cli_record_argv0(void);

void cli_record_init(cli_record *r, const char *cmd);
void cli_record_free(cli_record *r);
/* key = printf(fmt, ...); keys must be unique (a lookup finds the first) */
void cli_record_add(cli_record *r, const char *key, const char *fmt, ...)
#if defined(__GNUC__)
    __attribute__((format(printf, 3, 4)))
#endif
    ;
/* the value of key, NULL if absent */
const char *cli_record_get(const cli_record *r, const char *key);
/* The keys every run has (mbd_prov_fill): libmbd, features (with mbd-run's
 * own: cairo, mpi), codegen (the back end that ran the model's equations:
 * "interpreter" or "cc COMPILER -O1", as --codegen resolved), time,
 * command, model (name), model_file, model_sha256
 * (of the file's bytes) and param.NAME (every compiled parameter, --set
 * included, exactly).  The record also becomes the current one
 * (cli_record_current).  -1 with a message if the file cannot be read. */
int cli_record_model(cli_record *r, const mbd_model *m, const char *path);
/* method, dt, rtol, atol, step_time_max of the integrator (prefix.method, ...) */
void cli_record_sim(cli_record *r, const char *prefix, const mbd_sim_opts *so);
/* sim.* and the gait settings: map_steps, jacobian, fd_step, max_iter,
 * newton_tol, fp_tol */
void cli_record_gait(cli_record *r, const mbd_gait_opts *g);
/* A run's record for a command of cli_opts: cli_record_model, then sim.*
 * (gait 0) or cli_record_gait (gait 1), steps (when o->steps >= 0), tmax
 * (when > 0) and guess (the --guess / --at text, or "model": the model's
 * own start).  -1 with a message as cli_record_model. */
typedef struct cli_opts cli_opts;
int cli_record_opts(cli_record *r, const char *cmd, const mbd_model *m, const cli_opts *o, int gait);
/* x to as few digits as read back exactly (15 to 17) */
const char *cli_record_g(double x, char buf[32]);
/* key=a,b,c, each as cli_record_g */
void cli_record_vec(cli_record *r, const char *key, const double *v, int n);
/* 1 for a key that decides no number (features, codegen, time, command,
 * model_file, output, threads, mpi_ranks, record_sha256): not compared by
 * --resume */
int cli_record_is_note(const char *key);

/* The run's record that the plot and page writers put into their files
 * (set by cli_record_model; NULL before) */
const cli_record *cli_record_current(void);

/* output: the name of the file written (cli_record_output) */
void cli_record_output(const char *path, char *buf, size_t size);
/* The record's text with output and record_sha256 appended (malloc'd; NULL
 * when out of memory) */
char *cli_record_text(const cli_record *r, const char *output);
/* the text at the top of a CSV file */
void cli_record_write(FILE *f, const cli_record *r, const char *output);
/* "provenance": {...} (no braces around it; script: json_str_script) */
void cli_record_json(FILE *f, const cli_record *r, const char *output, int script);

/* One comment line of a file (without its line end): 1 if it is the record's
 * first line for r->cmd (any version; r->version says which), 0 for a
 * key=value line added to r, -1 if it is neither. */
int cli_record_parse_line(cli_record *r, const char *line);

/* A CSV read back by --resume (basin, sweep, gsn): its column names, then the
 * lines of its record, then the rows.  cli_resume_row gives the next row in
 * line: 1, or 0 at the end, or -1 after a message (a bad line, a comment
 * among the record's lines that is none of them); by the first row (or the
 * end) head, head_line, rec and have_rec say what came before it. */
typedef struct cli_resume_csv {
  FILE *f;
  const char *cmd, *path;
  long lineno, head_line;
  int have_head, have_rec, in_rows;
  char head[8192];
  cli_record rec;
} cli_resume_csv;
void cli_resume_init(cli_resume_csv *r, FILE *f, const char *cmd, const char *path);
int cli_resume_row(cli_resume_csv *r, char *line, size_t size);
/* a record's whole text (lines "# ..."); r->cmd is taken from the first line.
 * 0, or -1 when the text is not a record */
int cli_record_parse_text(cli_record *r, const char *text);
/* The checksum: 0 if record_sha256 is the SHA-256 of the lines before it;
 * else -1 with the reason in msg */
int cli_record_verify(const cli_record *r, char *msg, size_t size);
/* 0 if the file's record holds the same values as the run's (the notes
 * aside); else -1 with "KEY = A in the file, B in this run" (or "KEY is not
 * in the file") in msg. */
int cli_record_compare(const cli_record *file, const cli_record *run, char *msg, size_t size);
/* --resume's check of a file's record (have: the file has one) against the
 * run's: 0, or -1 with the message printed ("CMD: --resume: PATH: not the
 * same CMD: ..."; a file without a record, of an older record version or
 * with an edited record is refused too). */
int cli_record_check(const cli_record *file, int have, const cli_record *run, const char *path);

#endif
