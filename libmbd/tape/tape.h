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

#include "libmbd/sym/sym.h"
#include "libmbd/util/err.h"

typedef struct mbd_tape mbd_tape;

#define MBD_TAPE_MAX_INSTR (1 << 26)   /* instructions per tape (MBD_ELIMIT) */

/* A VAR reachable from an output but absent from inputs is an error
 * (MBD_ENAME, naming the variable).  An input that is not a VAR node is
 * MBD_EINVAL.  Returns NULL on error. */
mbd_tape *mbd_tape_compile(const mbd_sym *g, size_t n_in, const mbd_node *inputs,
                           size_t n_out, const mbd_node *outputs, mbd_err *err);
void mbd_tape_free(mbd_tape *t);

size_t mbd_tape_n_in(const mbd_tape *t);
size_t mbd_tape_n_out(const mbd_tape *t);
size_t mbd_tape_n_instr(const mbd_tape *t);     /* instructions (operations) on the tape */
size_t mbd_tape_work_size(const mbd_tape *t);   /* doubles needed by eval */

/* out[n_out] = f(in[n_in]).  work: mbd_tape_work_size() doubles. */
void mbd_tape_eval(const mbd_tape *t, const double *in, double *out, double *work);

/* Values and directional derivatives: out = f(in), dout = f'(in) * din.
 * work: 2 * mbd_tape_work_size() doubles.  Comparisons and logicals have zero
 * tangent; IF selects the tangent of the chosen branch. */
void mbd_tape_eval_tangent(const mbd_tape *t, const double *in, const double *din,
                           double *out, double *dout, double *work);

/* The same, always by the interpreter, also when generated code is attached
 * (mbd_tape_codegen): the reference the generated code is checked against. */
void mbd_tape_eval_interp(const mbd_tape *t, const double *in, double *out, double *work);
void mbd_tape_eval_tangent_interp(const mbd_tape *t, const double *in, const double *din,
                                  double *out, double *dout, double *work);

/* Generated code for a tape (libmbd/tape/codegen.h): the signatures of
 * mbd_tape_eval and mbd_tape_eval_tangent, the same results bit for bit. */
typedef void (*mbd_tape_fn)(const double *in, double *out, double *work);
typedef void (*mbd_tape_tangent_fn)(const double *in, const double *din, double *out,
                                    double *dout, double *work);

#endif
