/* libmbd/tape/tape_internal.h — the tape's instruction set and layout,
 * shared by the interpreter (tape.c) and the code generator (codegen.c).
 * Not installed. */
#ifndef MBD_TAPE_TAPE_INTERNAL_H
#define MBD_TAPE_TAPE_INTERNAL_H

#include <stdint.h>

#include "libmbd/tape/tape.h"

/* The instruction set: X(name, semantics ; tangent rule).
 *
 * Every instruction is `w[dst] = f(a, b, c)` where a, b, c name work slots
 * (w[a], ...) unless noted; operands an opcode does not read are 0.  v is the
 * instruction's result, x' the tangent of operand x (t = d/ds along din; the
 * tangents live in the second half of the work array).  Truth values are
 * 1.0/0.0, and NaN when an operand is NaN (NaN in the table: the result is
 * NaN if an operand is; for IF only the condition counts); any other non-zero
 * value is true.  The handlers call the mbd_sym_eval_* functions of sym.h,
 * the definition that mbd_sym_eval and constant folding use too: one
 * unordered test per logical instruction, none in the arithmetic.  IF
 * evaluates both branches (the tape has no jumps), as mbd_sym_eval does.
 *
 * Mapping from the graph: VAR and CONST are not instructions (their values
 * are copied to fixed slots before the loop, see the top of the file), POW
 * with a constant integer exponent |n| <= 64 -> POWI, a SIN and a COS of the
 * same operand -> one SINCOS (two results: w[dst] and w[b]), every other op
 * -> the opcode of the same name.  END closes every tape. */
#define MBD_TAPE_OPS(X)                                                        \
  X(END,   "stop                                ; stop")                     \
  X(ADD,   "a + b                               ; a' + b'")                  \
  X(SUB,   "a - b                               ; a' - b'")                  \
  X(MUL,   "a * b                               ; a'b + ab'")                \
  X(DIV,   "a / b                               ; (a' - v b') / b")          \
  X(NEG,   "-a                                  ; -a'")                      \
  X(POW,   "pow(a, b)                           ; b'=0: b pow(a,b-1) a', "   \
                                        "a'=0: v log(a) b', else v(b' log a + b a'/a)") \
  X(POWI,  "a^n, n = b (|n| <= 64), by squaring ; n a^(n-1) a'")             \
  X(SIN,   "sin(a)                              ; cos(a) a'")                \
  X(COS,   "cos(a)                              ; -sin(a) a'")               \
  X(SINCOS,"w[dst] = sin(a), w[b] = cos(a)      ; cos(a) a', -sin(a) a'")    \
  X(TAN,   "tan(a)                              ; (1 + v^2) a'")             \
  X(EXP,   "exp(a)                              ; v a'")                     \
  X(LOG,   "log(a)                              ; a' / a")                   \
  X(SQRT,  "sqrt(a)                             ; a' / (2 v)")               \
  X(ATAN2, "atan2(a, b)                         ; (b a' - a b') / (a^2 + b^2)") \
  X(ABS,   "fabs(a)                             ; a < 0 ? -a' : a'")         \
  X(LT,    "a <  b, NaN                         ; 0")                        \
  X(LE,    "a <= b, NaN                         ; 0")                        \
  X(GT,    "a >  b, NaN                         ; 0")                        \
  X(GE,    "a >= b, NaN                         ; 0")                        \
  X(EQ,    "a == b, NaN                         ; 0")                        \
  X(NE,    "a != b, NaN                         ; 0")                        \
  X(AND,   "a != 0 && b != 0, NaN               ; 0")                        \
  X(OR,    "a != 0 || b != 0, NaN               ; 0")                        \
  X(NOT,   "a == 0, NaN                         ; 0")                        \
  X(IF,    "a NaN ? NaN : a != 0 ? b : c        ; a NaN ? NaN : a != 0 ? b' : c'")

enum tape_op {
#define TAPE_X_ENUM(name, sem) T_##name,
  MBD_TAPE_OPS(TAPE_X_ENUM)
#undef TAPE_X_ENUM
  T_COUNT
};

/* Direct threading (GCC labels as values) unless -DMBD_TAPE_SWITCH. */
#if defined(__GNUC__) && !defined(MBD_TAPE_SWITCH)
#define TAPE_THREADED 1
#endif

/* dst/a/b/c are slot numbers except as documented above.  h is the address
 * of op's handler in mbd_tape_eval (32 bytes in all). */
typedef struct tape_instr {
#ifdef TAPE_THREADED
  const void *h;
#endif
  int32_t dst, a, b, c;
  uint8_t op;
} tape_instr;

/* Machine code for a tape (codegen.c): the functions and the shared object
 * they live in, released with the last tape that uses it. */
typedef struct mbd_tape_code mbd_tape_code;
void mbd_tape__code_release(mbd_tape_code *c);

struct mbd_tape {
  size_t n_in, n_out, n_instr, n_imm, n_fix, work_size;
  tape_instr *ins;   /* n_instr instructions, then END; the first n_pre the prefix */
  /* the parameter-only prefix (tape.h): pre is ins[0, n_pre) then END; the
   * rest, ins + n_pre, reads w[hslot[j]] = h[j] (j < n_hoist), pinned slots
   * the prefix wrote (outputs among them) */
  size_t n_pre, n_hoist, n_hin;
  tape_instr *pre;
  int32_t *hslot;
  int32_t *hin;      /* n_hin: the inputs the prefix reads, in order */
  double *imm;       /* n_imm values copied to w[n_in + i] (outputs, constants) */
  int32_t *fix;      /* n_fix pairs (i, s): out[i] = w[s] after the block copy */
  /* generated code (mbd_tape_codegen), NULL: interpreted */
  mbd_tape_fn fn;
  mbd_tape_tangent_fn tfn;
  mbd_tape_tangents_fn nfn;   /* all directions at once (NULL: one by one) */
  int many;          /* evaluated for several directions at once (mbd_tape_set_many) */
  mbd_tape_hoist_fn hfn;   /* with n_hoist > 0 */
  mbd_tape_rest_fn rfn;
  mbd_tape_code *code;
  /* the model's generated forward dynamics per contact mode (fwdgen.c; the
   * dynamics tape only): n_fwd entries indexed by the mask of active
   * contacts, NULL where not generated */
  void **fwd;
  size_t n_fwd;
};

#define POWI_MAX 64

#endif
