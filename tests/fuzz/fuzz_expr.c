/* tests/fuzz/fuzz_expr.c — libFuzzer harness for the expression layer:
 * bytes -> mbd_sym_parse (NULL resolver: every name is a variable) ->
 * mbd_sym_diff with respect to each variable -> mbd_tape_compile with all
 * variables as inputs -> mbd_tape_eval and mbd_tape_eval_tangent at a fixed
 * input.  Oracles beyond "no crash": a failing parse has a code and a
 * message; mbd_sym_print's text parses back to the same node (sym.h's
 * promise). */
#include <stddef.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include "libmbd/mbd.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
  mbd_err err;
  mbd_sym *g;
  mbd_node r, *nodes = NULL, *vars = NULL;
  mbd_tape *t = NULL;
  char *text, *pr = NULL;
  double *in = NULL, *din = NULL, *out = NULL, *dout = NULL, *work = NULL;
  int col = 0, nv;
  size_t need;

  text = malloc(size + 1);
  if (!text) return 0;
  memcpy(text, data, size);
  text[size] = '\0';
  g = mbd_sym_alloc();
  if (!g) abort();
  err.code = 0;
  err.msg[0] = '\0';
  r = mbd_sym_parse(g, text, NULL, NULL, &col, &err);
  if (r == MBD_NODE_ERR) {
    if (err.code >= 0 || err.msg[0] == '\0') abort();
    goto done;
  }

  /* print -> parse round trip */
  need = mbd_sym_print(g, r, NULL, 0);
  pr = malloc(need + 1);
  if (!pr) goto done;
  mbd_sym_print(g, r, pr, need + 1);
  if (strlen(pr) != need) abort();
  {
    mbd_node r2 = mbd_sym_parse(g, pr, NULL, NULL, &col, &err);
    /* a text over the parser's limits may be refused, never misread */
    if (r2 == MBD_NODE_ERR ? err.code != MBD_ELIMIT : r2 != r) abort();
  }

  nv = mbd_sym_var_count(g);
  nodes = malloc((size_t)(nv + 1) * sizeof *nodes);
  vars = malloc((size_t)(nv + 1) * sizeof *vars);
  if (!nodes || !vars) goto done;
  nodes[0] = r;
  for (int k = 0; k < nv; k++) {
    vars[k] = mbd_sym_var_node(g, k);
    nodes[1 + k] = mbd_sym_diff(g, r, vars[k]);
    if (nodes[1 + k] == MBD_NODE_ERR) {
      if (mbd_sym_status(g, &err) == MBD_OK || err.msg[0] == '\0') abort();
      goto done;
    }
  }
  t = mbd_tape_compile(g, (size_t)nv, vars, (size_t)nv + 1, nodes, &err);
  if (!t) {
    if (err.code >= 0 || err.msg[0] == '\0') abort();
    goto done;
  }
  in = malloc((size_t)(nv + 1) * sizeof *in);
  din = malloc((size_t)(nv + 1) * sizeof *din);
  out = malloc((size_t)(nv + 1) * sizeof *out);
  dout = malloc((size_t)(nv + 1) * sizeof *dout);
  work = malloc((2 * mbd_tape_work_size(t) + 1) * sizeof *work);
  if (!in || !din || !out || !dout || !work) goto done;
  for (int k = 0; k < nv; k++) {
    in[k] = 0.3 + 0.17 * k;
    din[k] = 1.0 - 0.05 * k;
  }
  mbd_tape_eval(t, in, out, work);
  mbd_tape_eval_tangent(t, in, din, out, dout, work);

done:
  free(in); free(din); free(out); free(dout); free(work);
  mbd_tape_free(t);
  free(nodes);
  free(vars);
  free(pr);
  mbd_sym_free(g);
  free(text);
  return 0;
}
