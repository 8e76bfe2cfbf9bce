/* libmbd/bindings/octave/mbd_mex.c — the Octave / MATLAB binding of libmbd:
 * one MEX gateway on the public C API (libmbd/mbd.h alone), called by the
 * wrappers mbd_load.m, mbd_fixedpoint.m, ... as mbd_mex('command', ...).
 * doc/octave.md is the user's guide.
 *
 *   Octave:  mkoctfile --mex -I<top> mbd_mex.c -lmbd      (make does this)
 *   MATLAB:  mex -R2018a -I<top> mbd_mex.c -lmbd  [-DMBD_MATLAB_UT -lut]
 *
 * Handles: a model lives in a slot of this file's table; the user holds a
 * uint64 scalar (magic << 48 | generation << 16 | slot).  Every call checks
 * the magic, the slot and the generation, so a freed, forged or reused
 * handle is the error mbd:handle, never a dangling pointer.
 *
 * Errors are raised only from the gateway's own frame, after everything this
 * call allocated is freed: never from inside a library callback (the error
 * unwinds the stack, and libmbd's frames must not be skipped).
 *
 * Complex results go out as two real arrays (re, im) that the .m wrappers
 * join: Octave 7.3 corrupts its heap when a MEX file fills an interleaved
 * complex array (mxCreateDoubleMatrix(n, 1, mxCOMPLEX) then
 * mxGetComplexDoubles), and the separate-parts API (mxGetPi) does not exist
 * in MATLAB's -R2018a API; real arrays are the same in both. */
#include "mex.h"

#include <math.h>
#include <signal.h>
#include <stdarg.h>
#include <stdbool.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "libmbd/mbd.h"

/* ---- Ctrl-C -------------------------------------------------------------
 * The MEX API has no documented way to see an interrupt.  Octave's signal
 * handler sets octave_interrupt_state (liboctave's quit.h, C linkage) at
 * once, and a long call polls it between samples and stops cleanly; MATLAB
 * has the undocumented utIsInterruptPending of libut (build with
 * -DMBD_MATLAB_UT -lut), else no check. */
#if defined(HAVE_OCTAVE)
extern sig_atomic_t octave_interrupt_state;
static int interrupt_pending(void) { return octave_interrupt_state > 0; }
#elif defined(MBD_MATLAB_UT)
extern bool utIsInterruptPending(void);
static int interrupt_pending(void) { return utIsInterruptPending(); }
#else
static int interrupt_pending(void) { return 0; }
#endif

/* ---- the handle table ---------------------------------------------------- */
#define HANDLE_MAGIC 0x4d42u   /* "MB" */
#define MAX_SLOTS 65535

typedef struct slot {
  uint32_t gen;           /* 0: free */
  mbd_model *m;
  mbd_state *s;           /* simulation, parameters */
  mbd_analysis *a;        /* NULL without a <section> */
  char *file;
} slot;

static slot *slots;
static int nslots, nlive;
static uint32_t last_gen;

static void slot_release(slot *sl)
{
  mbd_analysis_free(sl->a);
  mbd_state_free(sl->s);
  mbd_model_close(sl->m);
  free(sl->file);
  memset(sl, 0, sizeof *sl);
}

static void free_all(void)   /* mexAtExit: Octave/MATLAB unloads the file */
{
  for (int i = 0; i < nslots; i++)
    if (slots[i].gen) slot_release(&slots[i]);
  free(slots);
  slots = NULL;
  nslots = nlive = 0;
}

/* the function the user called, for messages: mbd_<command> */
static char fname[64];

static void fail(const char *id, const char *fmt, ...)
#if defined(__GNUC__)
  __attribute__((format(printf, 2, 3)))
#endif
  ;
static void fail(const char *id, const char *fmt, ...)
{
  char msg[MBD_ERR_MSG_SIZE + 128];
  va_list ap;
  va_start(ap, fmt);
  vsnprintf(msg, sizeof msg, fmt, ap);
  va_end(ap);
  mexErrMsgIdAndTxt(id, "%s", msg);
}

/* The identifier of a library error: mbd:<name of its code without MBD_E>,
 * lower case (MBD_EIO -> mbd:io, MBD_ENOCONV -> mbd:noconv). */
static const char *code_id(int code)
{
  switch (code) {
#define MBD_X_ID(name, value, text) case value: return "mbd:" #name;
    MBD_CODES(MBD_X_ID)
#undef MBD_X_ID
  }
  return "mbd:MBD_EUNKNOWN";
}

/* The analysis' cancel hook (mbd_analysis_set_cancel): polled after every
 * integrator step of a step map, Jacobian, fixed point or stability run,
 * also from the worker threads of a sweep (reading a sig_atomic_t). */
static int cancel_poll(void *ctx)
{
  (void)ctx;
  return interrupt_pending();
}

static void fail_lib(const mbd_err *err)
{
  if (err->code == MBD_ECANCEL) fail("mbd:interrupted", "%s: interrupted (Ctrl-C)", fname);
  const char *raw = code_id(err->code);   /* "mbd:MBD_EIO" */
  char id[48];
  size_t k = 4;
  memcpy(id, "mbd:", 4);
  for (const char *p = raw + 4 + (strncmp(raw + 4, "MBD_E", 5) == 0 ? 5 : 4); *p && k + 1 < sizeof id; p++)
    id[k++] = (char)(*p >= 'A' && *p <= 'Z' ? *p - 'A' + 'a' : *p);
  id[k] = 0;
  fail(id, "%s: %s", fname, err->msg[0] ? err->msg : mbd_strerror(err->code));
}

static slot *get_slot(const mxArray *h)
{
  uint64_t x;
  uint32_t gen;
  unsigned magic, i;
  if (!mxIsUint64(h) || mxIsComplex(h) || mxGetNumberOfElements(h) != 1)
    fail("mbd:handle", "%s: the first argument must be a model handle from mbd_load (a uint64 scalar)",
         fname);
  memcpy(&x, mxGetData(h), sizeof x);
  magic = (unsigned)(x >> 48);
  gen = (uint32_t)(x >> 16);
  i = (unsigned)(x & 0xffffu);
  if (magic != HANDLE_MAGIC || gen == 0)
    fail("mbd:handle", "%s: not a model handle from mbd_load", fname);
  if ((int)i >= nslots)
    fail("mbd:handle", "%s: not a live model handle (freed, or from before mbd_mex was cleared)", fname);
  if (slots[i].gen != gen)
    fail("mbd:handle", "%s: the model handle was freed (mbd_free)", fname);
  return &slots[i];
}

static mxArray *new_handle(int i)
{
  mxArray *h = mxCreateNumericMatrix(1, 1, mxUINT64_CLASS, mxREAL);
  uint64_t x = (uint64_t)HANDLE_MAGIC << 48 | (uint64_t)slots[i].gen << 16 | (uint64_t)i;
  memcpy(mxGetData(h), &x, sizeof x);
  return h;
}

/* ---- arguments ----------------------------------------------------------- */
static void need_args(int nrhs, int lo, int hi)
{
  char range[32];
  if (nrhs >= lo && nrhs <= hi) return;
  if (hi > lo) snprintf(range, sizeof range, "%d to %d", lo - 1, hi - 1);
  else snprintf(range, sizeof range, "%d", lo - 1);
  fail("mbd:args", "%s: %d argument%s given, it takes %s", fname, nrhs - 1, nrhs == 2 ? "" : "s", range);
}

/* A char row vector as a C string (mxMalloc'd: freed on error by the host). */
static char *get_string(const mxArray *x, const char *what)
{
  char *s;
  if (!mxIsChar(x) || (mxGetM(x) > 1 && mxGetNumberOfElements(x) > 0))
    fail("mbd:args", "%s: %s must be a string (a char row vector)", fname, what);
  if (!(s = mxArrayToString(x))) fail("mbd:nomem", "%s: out of memory", fname);
  return s;
}

static const double *get_doubles(const mxArray *x, size_t n, const char *what)
{
  if (!mxIsDouble(x) || mxIsComplex(x) || mxIsSparse(x))
    fail("mbd:args", "%s: %s must be a real double vector", fname, what);
  if (mxGetNumberOfElements(x) != n || (mxGetM(x) != 1 && mxGetN(x) != 1 && n > 0))
    fail("mbd:args", "%s: %s has %lu values, the model needs %lu", fname, what,
         (unsigned long)mxGetNumberOfElements(x), (unsigned long)n);
  return mxGetPr(x);
}

static double get_scalar(const mxArray *x, const char *what)
{
  if (!mxIsDouble(x) || mxIsComplex(x) || mxIsSparse(x) || mxGetNumberOfElements(x) != 1)
    fail("mbd:args", "%s: %s must be a real double scalar", fname, what);
  return *mxGetPr(x);
}

static mxArray *column(const double *x, size_t n)
{
  mxArray *a = mxCreateDoubleMatrix(n, 1, mxREAL);
  if (n) memcpy(mxGetPr(a), x, n * sizeof *x);
  return a;
}

static mxArray *names(const mbd_model *m, mbd_item kind)
{
  int n = mbd_model_count(m, kind);
  mxArray *c = mxCreateCellMatrix(n > 0 ? (size_t)n : 0, 1);
  char buf[256];
  for (int i = 0; i < n; i++) {
    mbd_model_name_of(m, kind, i, buf, sizeof buf);
    mxSetCell(c, (size_t)i, mxCreateString(buf));
  }
  return c;
}

static mbd_analysis *need_analysis(slot *sl)
{
  if (!sl->a)
    fail("mbd:model", "%s: model %s has no <section>: no step map, fixed point or stability", fname,
         mbd_model_name(sl->m));
  return sl->a;
}

/* ---- commands ------------------------------------------------------------ */
/* load(file, {'name=value', ...}) -> handle */
static void cmd_load(int nlhs, mxArray *plhs[], int nrhs, const mxArray *prhs[])
{
  mbd_err err = {0};
  const char **set = NULL;
  size_t nset = 0;
  int i;
  char *file;
  slot sl = {0};
  need_args(nrhs, 2, 3);
  (void)nlhs;
  file = get_string(prhs[1], "the model file name");
  if (nrhs == 3) {
    if (!mxIsCell(prhs[2])) fail("mbd:args", "%s: the overrides must be a cell array of strings", fname);
    nset = mxGetNumberOfElements(prhs[2]);
    set = mxCalloc(nset ? nset : 1, sizeof *set);
    for (size_t k = 0; k < nset; k++) {
      const mxArray *c = mxGetCell(prhs[2], k);
      if (!c) fail("mbd:args", "%s: override %lu is empty", fname, (unsigned long)k + 1);
      set[k] = get_string(c, "an override");
    }
  }
  for (i = 0; i < nslots && slots[i].gen; i++) {}
  if (i == nslots) {
    slot *grown;
    int n = nslots ? 2 * nslots : 16;
    if (nslots >= MAX_SLOTS) fail("mbd:limit", "%s: %d models are open (mbd_free some)", fname, nslots);
    if (n > MAX_SLOTS) n = MAX_SLOTS;
    if (!(grown = realloc(slots, (size_t)n * sizeof *slots))) fail("mbd:nomem", "%s: out of memory", fname);
    memset(grown + nslots, 0, (size_t)(n - nslots) * sizeof *slots);
    slots = grown;
    nslots = n;
  }
  if (!(sl.m = mbd_model_open(file, nset, set, &err))) fail_lib(&err);
  if (!(sl.s = mbd_state_new(sl.m, &err)) ||
      (mbd_model_count(sl.m, MBD_SECTION) > 0 && (!(sl.a = mbd_analysis_new(sl.m, &err)) ||
                                                  mbd_analysis_set_cancel(sl.a, cancel_poll, NULL, &err) != MBD_OK))) {
    slot_release(&sl);
    fail_lib(&err);
  }
  if (!(sl.file = malloc(strlen(file) + 1))) {
    slot_release(&sl);
    fail("mbd:nomem", "%s: out of memory", fname);
  }
  strcpy(sl.file, file);
  /* generations start at a random point each time this file is loaded, so
   * that a handle kept across `clear mbd_mex` (its table is gone) does not
   * name a new model by chance */
  if (last_gen == 0) last_gen = (uint32_t)time(NULL) * 2654435761u ^ (uint32_t)clock() ^ (uint32_t)(uintptr_t)&last_gen;
  if (++last_gen == 0) last_gen = 1;
  sl.gen = last_gen;
  slots[i] = sl;
  if (nlive++ == 0) mexLock();   /* the table must outlive `clear mbd_mex` */
  plhs[0] = new_handle(i);
}

static void cmd_free(int nlhs, mxArray *plhs[], int nrhs, const mxArray *prhs[])
{
  slot *sl;
  (void)nlhs, (void)plhs;
  need_args(nrhs, 2, 2);
  sl = get_slot(prhs[1]);
  slot_release(sl);
  if (--nlive == 0) mexUnlock();
}

/* info(h) -> struct of the model's names and sizes */
static void cmd_info(int nlhs, mxArray *plhs[], int nrhs, const mxArray *prhs[])
{
  static const char *fields[] = {"name", "file", "dim", "coordinates", "states", "params",
                                 "contacts", "section", "lambda_size", "libmbd", "api_version"};
  slot *sl;
  mxArray *s;
  (void)nlhs;
  need_args(nrhs, 2, 2);
  sl = get_slot(prhs[1]);
  s = mxCreateStructMatrix(1, 1, sizeof fields / sizeof *fields, fields);
  mxSetField(s, 0, "name", mxCreateString(mbd_model_name(sl->m)));
  mxSetField(s, 0, "file", mxCreateString(sl->file));
  mxSetField(s, 0, "dim", mxCreateDoubleScalar(mbd_model_dim(sl->m)));
  mxSetField(s, 0, "coordinates", names(sl->m, MBD_COORD));
  mxSetField(s, 0, "states", names(sl->m, MBD_STATE));
  mxSetField(s, 0, "params", names(sl->m, MBD_PARAM));
  mxSetField(s, 0, "contacts", names(sl->m, MBD_CONTACT));
  mxSetField(s, 0, "section", names(sl->m, MBD_SECTION));
  mxSetField(s, 0, "lambda_size", mxCreateDoubleScalar(mbd_state_size(sl->s, MBD_VEC_LAMBDA)));
  mxSetField(s, 0, "libmbd", mxCreateString(mbd_version()));
  mxSetField(s, 0, "api_version", mxCreateDoubleScalar(mbd_api_version()));
  plhs[0] = s;
}

/* params(h) -> [names, values]: the current parameters */
static void cmd_params(int nlhs, mxArray *plhs[], int nrhs, const mxArray *prhs[])
{
  mbd_err err = {0};
  slot *sl;
  int np;
  mxArray *v;
  need_args(nrhs, 2, 2);
  sl = get_slot(prhs[1]);
  np = mbd_state_size(sl->s, MBD_VEC_PARAMS);
  v = mxCreateDoubleMatrix((size_t)np, 1, mxREAL);
  if (mbd_state_get(sl->s, MBD_VEC_PARAMS, mxGetPr(v), (size_t)np, &err) != MBD_OK) fail_lib(&err);
  plhs[0] = names(sl->m, MBD_PARAM);
  if (nlhs > 1) plhs[1] = v;
}

/* set_param(h, name, value): the simulation state and the analysis */
static void cmd_set_param(int nlhs, mxArray *plhs[], int nrhs, const mxArray *prhs[])
{
  mbd_err err = {0};
  slot *sl;
  char *name;
  double x, old;
  (void)nlhs, (void)plhs;
  need_args(nrhs, 4, 4);
  sl = get_slot(prhs[1]);
  name = get_string(prhs[2], "the parameter name");
  x = get_scalar(prhs[3], "the parameter value");
  if (mbd_state_get_param(sl->s, name, &old, &err) != MBD_OK ||
      mbd_state_set_param(sl->s, name, x, &err) != MBD_OK)
    fail_lib(&err);
  if (sl->a && mbd_analysis_set_param(sl->a, name, x, &err) != MBD_OK) {
    mbd_err ignore;
    mbd_state_set_param(sl->s, name, old, &ignore);   /* both or neither */
    fail_lib(&err);
  }
}

/* set_option(h, name, 'value'): integrator options go to both, the
 * analysis' own (map_steps, jacobian, ...) to the analysis */
static void cmd_set_option(int nlhs, mxArray *plhs[], int nrhs, const mxArray *prhs[])
{
  mbd_err err = {0}, serr = {0};
  slot *sl;
  char *name, *value;
  int rs;
  (void)nlhs, (void)plhs;
  need_args(nrhs, 4, 4);
  sl = get_slot(prhs[1]);
  name = get_string(prhs[2], "the option name");
  value = get_string(prhs[3], "the option value");
  if (sl->a && mbd_analysis_set_option(sl->a, name, value, &err) != MBD_OK) fail_lib(&err);
  rs = mbd_state_set_option(sl->s, name, value, &serr);
  if (rs != MBD_OK && (!sl->a || rs != MBD_ENAME)) fail_lib(&serr);
}

/* initial(h) -> the model's own section point */
static void cmd_initial(int nlhs, mxArray *plhs[], int nrhs, const mxArray *prhs[])
{
  mbd_err err = {0};
  slot *sl;
  mbd_analysis *a;
  int nv;
  (void)nlhs;
  need_args(nrhs, 2, 2);
  sl = get_slot(prhs[1]);
  a = need_analysis(sl);
  nv = mbd_analysis_nv(a);
  plhs[0] = mxCreateDoubleMatrix((size_t)nv, 1, mxREAL);
  if (mbd_analysis_initial(a, mxGetPr(plhs[0]), (size_t)nv, &err) != MBD_OK) fail_lib(&err);
}

/* step_map(h, v) -> [sv, outcome, period, length] */
static void cmd_step_map(int nlhs, mxArray *plhs[], int nrhs, const mxArray *prhs[])
{
  mbd_err err = {0};
  mbd_step_result r;
  slot *sl;
  mbd_analysis *a;
  size_t nv;
  const double *v;
  (void)nlhs;
  need_args(nrhs, 3, 3);
  sl = get_slot(prhs[1]);
  a = need_analysis(sl);
  nv = (size_t)mbd_analysis_nv(a);
  v = get_doubles(prhs[2], nv, "v");
  plhs[0] = mxCreateDoubleMatrix(nv, 1, mxREAL);
  if (mbd_analysis_step_map(a, v, mxGetPr(plhs[0]), nv, &r, &err) != MBD_OK) fail_lib(&err);
  plhs[1] = mxCreateString(mbd_run_outcome_name(r.outcome));
  plhs[2] = mxCreateDoubleScalar(r.period);
  plhs[3] = mxCreateDoubleScalar(r.length);
}

static void cmd_jacobian(int nlhs, mxArray *plhs[], int nrhs, const mxArray *prhs[])
{
  mbd_err err = {0};
  slot *sl;
  mbd_analysis *a;
  size_t nv;
  const double *v;
  (void)nlhs;
  need_args(nrhs, 3, 3);
  sl = get_slot(prhs[1]);
  a = need_analysis(sl);
  nv = (size_t)mbd_analysis_nv(a);
  v = get_doubles(prhs[2], nv, "v");
  plhs[0] = mxCreateDoubleMatrix(nv, nv, mxREAL);
  if (mbd_analysis_jacobian(a, v, mxGetPr(plhs[0]), nv, &err) != MBD_OK) fail_lib(&err);
}

/* fixedpoint(h, guess) and stability(h, v) -> [v, re, im, J, info] */
static void cmd_fixedpoint(int nlhs, mxArray *plhs[], int nrhs, const mxArray *prhs[], int iterate)
{
  static const char *fields[] = {"converged", "fixed", "stable", "iterations", "residual",
                                 "max_abs", "period", "length"};
  mbd_err err = {0};
  mbd_fixedpoint_info fi;
  slot *sl;
  mbd_analysis *a;
  size_t nv;
  const double *v0;
  double *v, *re, *im, *J;
  mxArray *info;
  int rc;
  (void)nlhs;
  need_args(nrhs, 3, 3);
  sl = get_slot(prhs[1]);
  a = need_analysis(sl);
  nv = (size_t)mbd_analysis_nv(a);
  v0 = get_doubles(prhs[2], nv, iterate ? "the guess" : "v");
  plhs[0] = column(v0, nv);
  plhs[1] = mxCreateDoubleMatrix(nv, 1, mxREAL);
  plhs[2] = mxCreateDoubleMatrix(nv, 1, mxREAL);
  plhs[3] = mxCreateDoubleMatrix(nv, nv, mxREAL);
  v = mxGetPr(plhs[0]), re = mxGetPr(plhs[1]), im = mxGetPr(plhs[2]), J = mxGetPr(plhs[3]);
  rc = iterate ? mbd_analysis_fixedpoint(a, v, nv, J, re, im, &fi, &err)
               : mbd_analysis_stability(a, v, nv, J, re, im, &fi, &err);
  if (rc != MBD_OK) fail_lib(&err);
  info = mxCreateStructMatrix(1, 1, sizeof fields / sizeof *fields, fields);
  mxSetField(info, 0, "converged", mxCreateLogicalScalar(fi.converged != 0));
  mxSetField(info, 0, "fixed", mxCreateLogicalScalar(fi.fixed != 0));
  mxSetField(info, 0, "stable", mxCreateLogicalScalar(fi.stable != 0));
  mxSetField(info, 0, "iterations", mxCreateDoubleScalar(fi.iterations));
  mxSetField(info, 0, "residual", mxCreateDoubleScalar(fi.residual));
  mxSetField(info, 0, "max_abs", mxCreateDoubleScalar(fi.max_abs));
  mxSetField(info, 0, "period", mxCreateDoubleScalar(fi.period));
  mxSetField(info, 0, "length", mxCreateDoubleScalar(fi.length));
  plhs[4] = info;
}

/* ---- simulate: every sample into growing buffers ------------------------- */
typedef struct samples {
  size_t n, cap, max;
  int nq, nl;
  double *t, *q, *qd, *lam, *kind, *contact;
  int interrupted, too_many, nomem;
} samples;

static int grow(double **p, size_t n)
{
  double *x = realloc(*p, n * sizeof *x);
  if (!x) return -1;
  *p = x;
  return 0;
}

static int on_sample(void *ctx, const mbd_state *s, int kind, int contact)
{
  samples *b = ctx;
  if (interrupt_pending()) return b->interrupted = 1;
  if (b->n == b->max) return b->too_many = 1;
  if (b->n == b->cap) {
    size_t c = b->cap ? 2 * b->cap : 1024;
    if (c > b->max) c = b->max;
    if (grow(&b->t, c) || grow(&b->kind, c) || grow(&b->contact, c) ||
        grow(&b->q, c * (size_t)b->nq) || grow(&b->qd, c * (size_t)b->nq) ||
        (b->nl > 0 && grow(&b->lam, c * (size_t)b->nl)))
      return b->nomem = 1;
    b->cap = c;
  }
  b->t[b->n] = mbd_state_time(s);
  b->kind[b->n] = kind;
  b->contact[b->n] = contact;
  mbd_state_get(s, MBD_VEC_Q, b->q + b->n * (size_t)b->nq, (size_t)b->nq, NULL);
  mbd_state_get(s, MBD_VEC_QD, b->qd + b->n * (size_t)b->nq, (size_t)b->nq, NULL);
  if (b->nl > 0) mbd_state_get(s, MBD_VEC_LAMBDA, b->lam + b->n * (size_t)b->nl, (size_t)b->nl, NULL);
  b->n++;
  return 0;
}

static void samples_free(samples *b)
{
  free(b->t), free(b->q), free(b->qd), free(b->lam), free(b->kind), free(b->contact);
}

/* rows x cols out of a row-major buffer */
static mxArray *matrix_rows(const double *x, size_t rows, int cols)
{
  mxArray *a = mxCreateDoubleMatrix(rows, (size_t)(cols > 0 ? cols : 0), mxREAL);
  double *y = mxGetPr(a);
  for (size_t i = 0; i < rows; i++)
    for (int j = 0; j < cols; j++) y[i + (size_t)j * rows] = x[i * (size_t)cols + (size_t)j];
  return a;
}

/* simulate(h, steps, t_end, max_samples, start, x1, x2) with start 'initial'
 * (the model's <initial> state), 'section' (x1 = v) or 'state' (x1 = q,
 * x2 = qd) -> [t, q, qd, lambda, kind, contact, outcome, steps] */
static void cmd_simulate(int nlhs, mxArray *plhs[], int nrhs, const mxArray *prhs[])
{
  mbd_err err = {0};
  samples b;
  slot *sl;
  char *start;
  double steps, t_end, max;
  int rc, outcome = 0, done = 0, nq;
  (void)nlhs;
  need_args(nrhs, 6, 8);
  sl = get_slot(prhs[1]);
  steps = get_scalar(prhs[2], "steps");
  t_end = get_scalar(prhs[3], "t_end");
  max = get_scalar(prhs[4], "max_samples");
  start = get_string(prhs[5], "the start");
  if (!(steps == floor(steps) && steps >= 0 && steps <= 1e9))
    fail("mbd:args", "%s: steps must be a whole number >= 0 (0: no limit), not %g", fname, steps);
  if (isnan(t_end) || t_end <= 0)
    fail("mbd:args", "%s: t_end must be > 0 (Inf: none), not %g", fname, t_end);
  if (steps == 0 && isinf(t_end))
    fail("mbd:args", "%s: give 'steps' or a finite 't_end' (else the run may never end)", fname);
  if (!(max >= 1 && max <= 1e9)) fail("mbd:args", "%s: max_samples must be in 1 .. 1e9, not %g", fname, max);
  nq = mbd_model_count(sl->m, MBD_COORD);
  if (strcmp(start, "initial") == 0) {
    need_args(nrhs, 6, 6);
    rc = mbd_state_reset(sl->s, &err);
  } else if (strcmp(start, "section") == 0) {
    size_t nv = (size_t)mbd_model_count(sl->m, MBD_SECTION);
    need_args(nrhs, 7, 7);
    if (nv == 0)
      fail("mbd:model", "%s: model %s has no <section> to start from", fname, mbd_model_name(sl->m));
    rc = mbd_state_set_section(sl->s, get_doubles(prhs[6], nv, "the section point"), nv, &err);
  } else if (strcmp(start, "state") == 0) {
    const double *q, *qd;
    need_args(nrhs, 8, 8);
    q = get_doubles(prhs[6], (size_t)nq, "q");
    qd = get_doubles(prhs[7], (size_t)nq, "qd");
    rc = mbd_state_reset(sl->s, &err);
    if (rc == MBD_OK) rc = mbd_state_set(sl->s, MBD_VEC_Q, q, (size_t)nq, &err);
    if (rc == MBD_OK) rc = mbd_state_set(sl->s, MBD_VEC_QD, qd, (size_t)nq, &err);
  } else {
    fail("mbd:args", "%s: the start must be 'initial', 'section' or 'state', not '%s'", fname, start);
    return;
  }
  if (rc != MBD_OK) fail_lib(&err);
  memset(&b, 0, sizeof b);
  b.nq = nq;
  b.nl = mbd_state_size(sl->s, MBD_VEC_LAMBDA);
  b.max = (size_t)max;
  rc = mbd_state_simulate(sl->s, (int)steps, t_end, on_sample, &b, &outcome, &done, &err);
  if (rc < 0 || b.interrupted || b.nomem || b.too_many) {
    samples_free(&b);
    if (b.interrupted) fail("mbd:interrupted", "%s: interrupted (Ctrl-C)", fname);
    if (b.nomem) fail("mbd:nomem", "%s: out of memory for the samples", fname);
    if (b.too_many)
      fail("mbd:limit", "%s: the run needs more than max_samples = %.0f samples", fname, max);
    fail_lib(&err);
  }
  plhs[0] = column(b.t, b.n);
  plhs[1] = matrix_rows(b.q, b.n, b.nq);
  plhs[2] = matrix_rows(b.qd, b.n, b.nq);
  plhs[3] = matrix_rows(b.lam, b.n, b.nl);
  plhs[4] = column(b.kind, b.n);
  plhs[5] = column(b.contact, b.n);
  plhs[6] = mxCreateString(mbd_run_outcome_name(outcome));
  plhs[7] = mxCreateDoubleScalar(done);
  samples_free(&b);
}

/* ---- sweep: each point into the output arrays ---------------------------- */
typedef struct sweep_out {
  size_t npts, nv;
  double *value, *v, *re, *im, *ok, *stable;
  int interrupted;
} sweep_out;

static int on_point(void *ctx, int i, int n, double param, int ok, const double *v,
                    const double *re, const double *im, int nv, int stable)
{
  sweep_out *o = ctx;
  (void)n;
  if (i >= 0 && (size_t)i < o->npts && (size_t)nv == o->nv) {
    o->value[i] = param;
    o->ok[i] = ok != 0;
    o->stable[i] = ok && stable;
    for (size_t j = 0; j < o->nv; j++) {   /* rows: points, columns: variables */
      o->v[(size_t)i + j * o->npts] = ok ? v[j] : NAN;
      o->re[(size_t)i + j * o->npts] = ok ? re[j] : NAN;
      o->im[(size_t)i + j * o->npts] = ok ? im[j] : NAN;
    }
  }
  if (interrupt_pending()) return o->interrupted = 1;
  return 0;
}

/* sweep(h, param, from, to, npts, guess) -> [value, v, re, im, ok, stable,
 * n_done]: the fixed point followed along a parameter (mbd_analysis_sweep) */
static void cmd_sweep(int nlhs, mxArray *plhs[], int nrhs, const mxArray *prhs[])
{
  mbd_err err = {0};
  sweep_out o;
  slot *sl;
  mbd_analysis *a;
  char *param;
  double from, to, npts;
  const double *guess;
  int done = 0;
  (void)nlhs;
  need_args(nrhs, 7, 7);
  sl = get_slot(prhs[1]);
  a = need_analysis(sl);
  param = get_string(prhs[2], "the parameter name");
  from = get_scalar(prhs[3], "from");
  to = get_scalar(prhs[4], "to");
  npts = get_scalar(prhs[5], "npts");
  if (!(npts == floor(npts) && npts >= 1 && npts <= 1e6))
    fail("mbd:args", "%s: npts must be a whole number in 1 .. 1e6, not %g", fname, npts);
  memset(&o, 0, sizeof o);
  o.nv = (size_t)mbd_analysis_nv(a);
  o.npts = (size_t)npts;
  guess = get_doubles(prhs[6], o.nv, "the guess");
  for (int k = 0; k < 6; k++) {
    plhs[k] = mxCreateDoubleMatrix(o.npts, k == 0 || k >= 4 ? 1 : o.nv, mxREAL);
    double *x = mxGetPr(plhs[k]);
    for (size_t j = 0; j < mxGetNumberOfElements(plhs[k]); j++) x[j] = k >= 4 ? 0 : NAN;
  }
  o.value = mxGetPr(plhs[0]), o.v = mxGetPr(plhs[1]), o.re = mxGetPr(plhs[2]);
  o.im = mxGetPr(plhs[3]), o.ok = mxGetPr(plhs[4]), o.stable = mxGetPr(plhs[5]);
  if (mbd_analysis_sweep(a, param, from, to, (int)o.npts, guess, o.nv, on_point, &o, &done, &err) != MBD_OK)
    fail_lib(&err);
  if (o.interrupted) fail("mbd:interrupted", "%s: interrupted (Ctrl-C) after %d of %lu points", fname, done,
                          (unsigned long)o.npts);
  plhs[6] = mxCreateDoubleScalar(done);
}

/* eigenvalues(A) -> [re, im] of any square matrix */
static void cmd_eigenvalues(int nlhs, mxArray *plhs[], int nrhs, const mxArray *prhs[])
{
  mbd_err err = {0};
  size_t n;
  (void)nlhs;
  need_args(nrhs, 2, 2);
  if (!mxIsDouble(prhs[1]) || mxIsComplex(prhs[1]) || mxIsSparse(prhs[1]) ||
      mxGetNumberOfDimensions(prhs[1]) != 2 || mxGetM(prhs[1]) != mxGetN(prhs[1]))
    fail("mbd:args", "%s: the matrix must be a real square double matrix", fname);
  n = mxGetM(prhs[1]);
  plhs[0] = mxCreateDoubleMatrix(n, 1, mxREAL);
  plhs[1] = mxCreateDoubleMatrix(n, 1, mxREAL);
  if (n && mbd_eigenvalues(n, mxGetPr(prhs[1]), mxGetPr(plhs[0]), mxGetPr(plhs[1]), &err) != MBD_OK)
    fail_lib(&err);
}

/* ---- the gateway --------------------------------------------------------- */
typedef void (*command_fn)(int, mxArray *[], int, const mxArray *[]);

static void cmd_fp(int nlhs, mxArray *plhs[], int nrhs, const mxArray *prhs[])
{
  cmd_fixedpoint(nlhs, plhs, nrhs, prhs, 1);
}

static void cmd_stab(int nlhs, mxArray *plhs[], int nrhs, const mxArray *prhs[])
{
  cmd_fixedpoint(nlhs, plhs, nrhs, prhs, 0);
}

static const struct {
  const char *name;
  command_fn f;
  int nout;   /* outputs it fills (the caller may take fewer) */
} commands[] = {
  {"load", cmd_load, 1},           {"free", cmd_free, 0},
  {"info", cmd_info, 1},           {"params", cmd_params, 2},
  {"set_param", cmd_set_param, 0}, {"set_option", cmd_set_option, 0},
  {"initial", cmd_initial, 1},     {"step_map", cmd_step_map, 4},
  {"jacobian", cmd_jacobian, 1},   {"fixedpoint", cmd_fp, 5},
  {"stability", cmd_stab, 5},      {"simulate", cmd_simulate, 8},
  {"sweep", cmd_sweep, 7},         {"eigenvalues", cmd_eigenvalues, 2},
};

void mexFunction(int nlhs, mxArray *plhs[], int nrhs, const mxArray *prhs[])
{
  static int registered;
  char cmd[32];
  mxArray *out[8] = {0};   /* the most any command gives */
  size_t i, n = sizeof commands / sizeof *commands;
  if (!registered) {
    mexAtExit(free_all);
    registered = 1;
  }
  snprintf(fname, sizeof fname, "mbd_mex");
  if (nrhs < 1 || !mxIsChar(prhs[0]) || mxGetNumberOfElements(prhs[0]) >= sizeof cmd ||
      mxGetString(prhs[0], cmd, sizeof cmd) != 0)
    fail("mbd:args", "mbd_mex: the first argument must be a command (use mbd_load, mbd_fixedpoint, ...)");
  for (i = 0; i < n && strcmp(cmd, commands[i].name) != 0; i++) {}
  if (i == n) fail("mbd:args", "mbd_mex: unknown command '%s'", cmd);
  snprintf(fname, sizeof fname, "mbd_%s", cmd);
  if (nlhs > (commands[i].nout > 0 ? commands[i].nout : 1))
    fail("mbd:args", "%s: too many outputs (%d; it gives %d)", fname, nlhs, commands[i].nout);
  /* the command fills all its outputs; hand over those asked for */
  commands[i].f(commands[i].nout, out, nrhs, prhs);
  for (int k = 0; k < commands[i].nout; k++) {
    if (k < (nlhs > 0 ? nlhs : 1)) plhs[k] = out[k];
    else if (out[k]) mxDestroyArray(out[k]);
  }
}
