/* tests/fuzz/fuzz_cli.c — libFuzzer harness for mbd-run's option parser
 * (mbd-run/cli.c): the input is split into argv words at white space; the
 * first word (if any) is the subcommand name used in messages; cli_parse runs
 * with every option allowed, and a --guess/--at value goes through
 * cli_parse_vec for 1 to 4 components.  cli_error writes to stderr (run
 * libFuzzer with -close_fd_mask=2 to keep it quiet). */
#include <stddef.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include "mbd-run/cli.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

#define ALL_OPTS "set method dt tol steps tmax out format guess at jacobian map-steps max-iter plot"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
  char *buf, **argv;
  int argc = 0;
  size_t i;
  cli_opts o;

  if (size > 65536) return 0;
  buf = malloc(size + 1);
  argv = malloc((size / 2 + 2) * sizeof *argv);
  if (!buf || !argv) {
    free(buf);
    free(argv);
    return 0;
  }
  memcpy(buf, data, size);
  buf[size] = '\0';
  for (i = 0; i < size;) {
    while (i < size && (buf[i] == ' ' || buf[i] == '\n' || buf[i] == '\t' || buf[i] == '\0'))
      buf[i++] = '\0';
    if (i >= size) break;
    argv[argc++] = buf + i;
    while (i < size && buf[i] != ' ' && buf[i] != '\n' && buf[i] != '\t' && buf[i] != '\0') i++;
  }
  argv[argc] = NULL;
  if (argc > 0 && cli_parse(argc - 1, argv + 1, argv[0], ALL_OPTS, &o) == 0) {
    double v[4];
    (void)cli_model_path(&o);
    if (o.have_vec && o.vec)
      for (int n = 1; n <= 4; n++) (void)cli_parse_vec(o.vec, n, v, "--guess");
  }
  free(argv);
  free(buf);
  return 0;
}
