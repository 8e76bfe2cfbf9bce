/* mbd-run/record.h — the record of a run: the settings that determine its
 * result (the model file's SHA-256, the compiled parameters, the grid, the
 * integrator, ...), written as "# key=value" comment lines at the top of the
 * CSV files that --resume reads back, and compared there key by key, so that
 * a file of another experiment is refused naming what differs.  A reader of
 * the CSV skips the lines that begin with '#'.  The first line is
 * "# mbd-run CMD record 1" (CMD: basin or sweep); keys are unique; a value
 * is printable text (control characters are written as \xHH) of at most
 * 2047 bytes (longer ones are cut, ending in "..."), so that a record line
 * fits the readers' 4 KiB lines. */
#ifndef MBD_RUN_RECORD_H
#define MBD_RUN_RECORD_H

#include <stddef.h>
#include <stdint.h>
#include <stdio.h>

#include "libmbd/mbd.h"

typedef struct cli_record {
  char cmd[16];
  int n, cap;
  char **key, **val;
  int oom;
} cli_record;

void cli_record_init(cli_record *r, const char *cmd);
void cli_record_free(cli_record *r);
/* key = printf(fmt, ...); keys must be unique (a lookup finds the first) */
void cli_record_add(cli_record *r, const char *key, const char *fmt, ...)
#if defined(__GNUC__)
    __attribute__((format(printf, 3, 4)))
#endif
    ;
/* model (name), model_sha256 (of the file's bytes) and param.NAME (every
 * compiled parameter, --set included, exactly).  -1 with a message if
 * the file cannot be read. */
int cli_record_model(cli_record *r, const mbd_model *m, const char *path);
/* method, dt, rtol, atol, step_time_max of the integrator (prefix.method, ...) */
void cli_record_sim(cli_record *r, const char *prefix, const mbd_sim_opts *so);
/* x to as few digits as read back exactly (15 to 17) */
const char *cli_record_g(double x, char buf[32]);
/* key=a,b,c, each as cli_record_g */
void cli_record_vec(cli_record *r, const char *key, const double *v, int n);
void cli_record_write(FILE *f, const cli_record *r);
/* One comment line of a file (without its line end): 1 if it is the record's
 * first line for r->cmd, 0 for a key=value line added to r, -1 if it is
 * neither (a comment of another kind). */
int cli_record_parse_line(cli_record *r, const char *line);
/* 0 if the file's record holds the same values as the run's; else -1 with
 * "KEY = A in the file, B in this run" (or "KEY is not in the file") in msg. */
int cli_record_compare(const cli_record *file, const cli_record *run, char *msg, size_t size);
/* --resume's check of a file's record (have: the file has one) against the
 * run's: 0, or -1 with the message printed ("CMD: --resume: PATH: not the
 * same CMD: ..."; a file without a record is refused too). */
int cli_record_check(const cli_record *file, int have, const cli_record *run, const char *path);

/* SHA-256 of a buffer, as 64 hex digits */
void cli_sha256_hex(const void *data, size_t n, char hex[65]);

#endif
