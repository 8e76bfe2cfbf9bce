/* libmbd/tape/codegen.h — tapes compiled to machine code (issue 16).
 *
 * mbd_tape_emit_c() writes one C translation unit with two functions per
 * tape, `void mbd_cg<k>(const double *in, double *out, double *w)` and
 * `void mbd_cg<k>_t(in, din, out, dout, w)`: the tape's instructions as
 * straight-line code, one C statement per instruction in the tape's order,
 * each slot a local variable, constants as exact hexadecimal literals, SINCOS
 * as the sin and cos of one operand (fused by the compiler into sincos, as in
 * the interpreter), POWI and the truth-valued operators as the interpreter's
 * definitions.  Compiled with -ffp-contract=off (no fused multiply-add) and
 * without -ffast-math, every operation rounds as the interpreter's does, so
 * the results are the interpreter's bit for bit (tests/test_codegen.c checks
 * it on every model at 2000 random points, values and tangents).
 *
 * mbd_tape_codegen() compiles the tapes with the system C compiler found by
 * configure (or $MBD_CODEGEN_CC), started by posix_spawn with an argument
 * vector (never a shell) in a private directory made by mkdtemp (mode 0700,
 * removed afterwards), loads the shared object with dlopen and attaches the
 * functions: mbd_tape_eval and mbd_tape_eval_tangent then call them.  On any
 * failure (no compiler, compiler error, dlopen) nothing is attached, the
 * tapes stay interpreted and the message says why.  Why the system compiler
 * and not libgccjit: doc/performance.md (measured by tests/bench/bench_codegen).
 *
 * Compiled code is cached under $XDG_CACHE_HOME/libmbd (~/.cache/libmbd),
 * keyed by a hash of the generated source, the compiler and the libmbd
 * version; entries are verified before they are loaded (codegen.c says how;
 * $MBD_CODEGEN_CACHE=off disables the cache).
 *
 * The attached code is shared by the tapes of one call and unloaded with the
 * last of them (mbd_tape_free).  Attach before the tapes are shared between
 * threads; evaluation stays thread-safe and allocation-free. */
#ifndef MBD_TAPE_CODEGEN_H
#define MBD_TAPE_CODEGEN_H

#include <stdio.h>

#include "libmbd/tape/tape.h"

/* Emit the C source of the tapes (see above).  MBD_OK, or MBD_EIO. */
int mbd_tape_emit_c(FILE *f, mbd_tape *const *tapes, size_t n, mbd_err *err);

typedef struct mbd_codegen_stats {
  double t_emit, t_compile, t_load;   /* seconds */
  size_t n_instr;                     /* instructions of all tapes */
  char compiler[256];                 /* the compiler used */
  int cached;                         /* 1: loaded from the cache, not compiled */
  char cache[4096];                   /* the cache entry ("" without a cache) */
} mbd_codegen_stats;

/* Compile and attach (see above); tapes already compiled are skipped.
 * opt: the optimisation flag ("-O1", "-O2"; NULL: "-O1", see
 * doc/performance.md).  stats may be NULL.  MBD_OK, or < 0 with the tapes
 * left interpreted (MBD_EIO: no compiler, a failed compilation or load;
 * MBD_ENOMEM; MBD_ELIMIT for a source too large to compile). */
int mbd_tape_codegen(mbd_tape *const *tapes, size_t n, const char *opt, mbd_codegen_stats *stats,
                     mbd_err *err);

/* 1 if generated code is attached to t */
int mbd_tape_is_compiled(const mbd_tape *t);

/* The GNU build ID of the object holding libmbd's code into id (at most
 * size bytes); its length, 0 when there is none (the cache then keys on the
 * generated source alone). */
size_t mbd_codegen_build_id(unsigned char *id, size_t size);

/* The run-time C compiler: $MBD_CODEGEN_CC if set and not empty, else the
 * one configure found, else NULL (the build has no code generator). */
const char *mbd_codegen_cc(void);

/* ---- the model's tapes, and the choice off / auto / on ---------------- */

typedef enum { MBD_CODEGEN_OFF = 0, MBD_CODEGEN_AUTO = 1, MBD_CODEGEN_ON = 2 } mbd_codegen_mode;

/* "off", "auto", "on" -> *mode; 0, or -1 for anything else */
int mbd_codegen_mode_parse(const char *s, mbd_codegen_mode *mode);
const char *mbd_codegen_mode_name(mbd_codegen_mode mode);

/* $MBD_CODEGEN (off|auto|on) if set and valid, else def (library users: the
 * environment variable of issue 16) */
mbd_codegen_mode mbd_codegen_mode_env(mbd_codegen_mode def);

typedef struct mbd_model mbd_model;

/* Compile every tape of m (dynamics, positions, auxiliaries, fails, initial
 * state, drawing) in one compiler run and attach the code.
 *   OFF: nothing; returns MBD_OK.
 *   ON: compile; a failure is returned (< 0, tapes interpreted).
 *   AUTO: compile only when evals (the expected tape evaluations of the run;
 *     < 0: unknown, compile) make it worth it: evals × instructions × the
 *     interpreter's saving per instruction above the expected compile time
 *     (doc/performance.md); otherwise use the code only if it is in the
 *     cache; a model of more than 20 000 instructions is never compiled
 *     (its compile time grows faster than linearly: doc/performance.md).
 *     A failure returns MBD_OK with the reason in err->msg and err->code
 *     (< 0), for the caller's one-line note.
 * *used (may be NULL): 1 when the model's tapes run compiled code. */
int mbd_model_codegen(mbd_model *m, mbd_codegen_mode mode, double evals, int *used,
                      mbd_codegen_stats *stats, mbd_err *err);

/* ---- generated forward dynamics (libmbd/tape/fwdgen.c) --------------- */

/* One contact mode's forward dynamics after the dynamics tape: from the
 * state in and the tape outputs dyn, the factor of M̄ (a, dinv: the dense
 * backend's storage, mbd_la_dense_small), B = M̄⁻¹[f̄ | D_Rᵀ], the factored
 * Schur complement S, q̈ and the forces of the mode's rows (lam; lambda:
 * on every component, 0 off the rows, which go to rows); 0, or 1
 * when the general path must decide (a pivot that is not positive, a value
 * that is not finite).  fwdgen.c says what it computes and in which order. */
typedef int (*mbd_fwd_fn)(const double *in, const double *dyn, double *a, double *dinv, double *B,
                          double *S, double *qdd, double *lam, double *lambda, int *rows);

/* Emit the forward functions `mbd_fwd<mask>` of m (mask: the active
 * contacts, bit c for contact c) for the modes fwdgen.c generates, into the
 * translation unit of the tapes; *masks (mbd_free) receives the *n masks
 * emitted (none for a model that does not qualify).  MBD_OK or MBD_ENOMEM. */
int mbd_fwd_emit_c(FILE *f, const mbd_model *m, unsigned **masks, size_t *n, mbd_err *err);

/* The generated forward dynamics of the mode mask attached to the dynamics
 * tape t, or NULL (not generated: the general path). */
mbd_fwd_fn mbd_tape_forward(const mbd_tape *t, unsigned mask);

#endif
