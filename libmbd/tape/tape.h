/* libmbd/tape/tape.h — flat instruction tapes compiled from graph outputs.
 *
 * mbd_tape_compile() takes a set of output nodes of a graph and the list of
 * VAR nodes that are the tape's inputs, in the order of the input vector
 * (coordinates, velocities, parameters, ... as the caller declares).  It emits
 * the reachable nodes once each in topological order (dead code removed),
 * assigns work slots with reuse (a slot is freed after its last use; inputs,
 * constants and outputs have fixed slots), and stores the result as an
 * immutable tape.  Parameters stay inputs, so changing
 * a parameter never recompiles.
 *
 * Hoisting (mbd_tape_compile_split): the instructions whose operands are, transitively,
 * only the inputs [p0, p1) (the parameters) and constants come first on the
 * tape, as its parameter-only prefix (the slope's sin and cos, products like
 * m l g).  mbd_tape_hoist runs the prefix alone and leaves the values the rest
 * of the tape reads in h (mbd_tape_n_hoist doubles);
 * mbd_tape_eval_hoisted runs only the rest, reading them from h.  The
 * caller keeps h while the parameters stay the same bits (the engine's
 * mbd_data compares them at every evaluation).  The order of the
 * instructions within the prefix and within the rest is the tape's, and each
 * instruction computes what it did before, so the results are bit for bit
 * those of mbd_tape_eval.  Tangents always run the whole tape: their
 * direction may have parameter components (∂/∂parameter in a sweep).
 *
 * Evaluation uses caller-owned work memory (mbd_tape_work_size() doubles for
 * values; twice that for the tangent mode) and never allocates; the same tape
 * may be evaluated by several threads with separate work arrays.
 *
 * Instruction set (declared in tape.c next to the interpreter; documented
 * there): one instruction per graph node other than VAR and CONST,
 * `dst = op(a, b, c)` on work slots, plus POWI (integer power, exponent
 * immediate) and SINCOS (a SIN and a COS of the same operand).  Inputs and
 * constants are copied into the work array before the instructions run and
 * the outputs out of it afterwards, so they are not instructions.  The
 * tangent mode runs the same instructions and propagates directional
 * derivatives alongside.  Results are those of mbd_sym_eval (see tape.c). */
#ifndef MBD_TAPE_TAPE_H
#define MBD_TAPE_TAPE_H

#include <stddef.h>
#include <stdint.h>

#include "libmbd/sym/sym.h"
#include "libmbd/util/err.h"

typedef struct mbd_tape mbd_tape;

#define MBD_TAPE_MAX_INSTR (1 << 26)   /* instructions per tape (MBD_ELIMIT) */

/* A VAR reachable from an output but absent from inputs is an error
 * (MBD_ENAME, naming the variable).  An input that is not a VAR node is
 * MBD_EINVAL.  Returns NULL on error. */
mbd_tape *mbd_tape_compile(const mbd_sym *g, size_t n_in, const mbd_node *inputs,
                           size_t n_out, const mbd_node *outputs, mbd_err *err);
/* The same, with inputs [p0, p1) as the parameters whose prefix is hoisted
 * (see above; p0 = p1: nothing hoisted, as mbd_tape_compile). */
mbd_tape *mbd_tape_compile_split(const mbd_sym *g, size_t n_in, const mbd_node *inputs,
                                 size_t n_out, const mbd_node *outputs, size_t p0, size_t p1,
                                 mbd_err *err);
void mbd_tape_free(mbd_tape *t);

size_t mbd_tape_n_in(const mbd_tape *t);
size_t mbd_tape_n_out(const mbd_tape *t);
size_t mbd_tape_n_instr(const mbd_tape *t);     /* instructions (operations) on the tape */
size_t mbd_tape_work_size(const mbd_tape *t);   /* doubles needed by eval */

/* out[n_out] = f(in[n_in]).  work: mbd_tape_work_size() doubles. */
void mbd_tape_eval(const mbd_tape *t, const double *in, double *out, double *work);

/* The parameter-only prefix: mbd_tape_n_hoist() values (0: nothing hoisted)
 * that depend only on in[p0, p1); mbd_tape_n_pre() instructions. */
size_t mbd_tape_n_hoist(const mbd_tape *t);
size_t mbd_tape_n_pre(const mbd_tape *t);
/* The inputs the prefix reads (*idx: their positions, ascending; the count
 * returned): h is a function of these alone. */
size_t mbd_tape_hoist_inputs(const mbd_tape *t, const int32_t **idx);
/* h[n_hoist] from the parameters of in (the prefix).  work: as mbd_tape_eval. */
void mbd_tape_hoist(const mbd_tape *t, const double *in, double *h, double *work);
/* out = f(in) with the prefix's values from h, which mbd_tape_hoist computed
 * from parameters equal (bit for bit) to those of in: the result is then
 * mbd_tape_eval's.  In a tape without a prefix h is not read. */
void mbd_tape_eval_hoisted(const mbd_tape *t, const double *in, const double *h, double *out,
                           double *work);

/* Values and directional derivatives: out = f(in), dout = f'(in) * din.
 * work: 2 * mbd_tape_work_size() doubles.  Comparisons and logicals have zero
 * tangent; IF selects the tangent of the chosen branch. */
void mbd_tape_eval_tangent(const mbd_tape *t, const double *in, const double *din,
                           double *out, double *dout, double *work);

/* nt directions: dout + j ldout = f'(in) * (din + j ldin), j < nt, and out
 * = f(in) — each direction's bits those of mbd_tape_eval_tangent, the
 * values computed once where generated code has the function (a tape
 * marked by mbd_tape_set_many, up to 20000 instructions), else direction
 * by direction.  Neither out nor
 * any dout may overlap in or a din. */
void mbd_tape_eval_tangents(const mbd_tape *t, const double *in, int nt, const double *din,
                            size_t ldin, double *out, double *dout, size_t ldout, double *work);
/* Mark t as one mbd_tape_eval_tangents is called on: generated code then
 * has the function of all directions at once for it (before compiling). */
void mbd_tape_set_many(mbd_tape *t);

/* The same, always by the interpreter, also when generated code is attached
 * (mbd_tape_codegen): the reference the generated code is checked against. */
void mbd_tape_eval_interp(const mbd_tape *t, const double *in, double *out, double *work);
void mbd_tape_eval_tangent_interp(const mbd_tape *t, const double *in, const double *din,
                                  double *out, double *dout, double *work);
void mbd_tape_hoist_interp(const mbd_tape *t, const double *in, double *h, double *work);
void mbd_tape_eval_hoisted_interp(const mbd_tape *t, const double *in, const double *h,
                                  double *out, double *work);

/* Generated code for a tape (libmbd/tape/codegen.h): the signatures of
 * mbd_tape_eval and mbd_tape_eval_tangent, the same results bit for bit. */
typedef void (*mbd_tape_fn)(const double *in, double *out, double *work);
typedef void (*mbd_tape_tangent_fn)(const double *in, const double *din, double *out,
                                    double *dout, double *work);
/* and of mbd_tape_eval_tangents (no work memory) */
typedef void (*mbd_tape_tangents_fn)(const double *in, int nt, const double *din, size_t ldin,
                                     double *out, double *dout, size_t ldout);
/* and of mbd_tape_hoist and mbd_tape_eval_hoisted (no work memory) */
typedef void (*mbd_tape_hoist_fn)(const double *in, double *h);
typedef void (*mbd_tape_rest_fn)(const double *in, const double *h, double *out);

/* The generated code of mbd_tape_eval_hoisted for t (a tape with a
 * parameter-only prefix, compiled), or NULL: for a caller that evaluates t
 * many times with a prefix it keeps current itself (an integrator's
 * stages), without the dispatch at every call. */
mbd_tape_rest_fn mbd_tape_rest(const mbd_tape *t);

#endif
