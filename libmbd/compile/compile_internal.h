/* libmbd/compile/compile_internal.h — test hooks of the compiler.  Not
 * installed; only tests use it. */
#ifndef MBD_COMPILE_COMPILE_INTERNAL_H
#define MBD_COMPILE_COMPILE_INTERNAL_H

/* With on != 0, mbd_compile assembles the TMT equations densely: every
 * expression is differentiated by every coordinate and M̄(i, j) sums over
 * every mass coordinate, as before the assembly used the tree's sparsity.
 * tests/test_compile compares the two.  A process-wide switch, not thread
 * safe: set it only while no other thread compiles. */
void mbd_compile_test_dense_tmt(int on);

#endif
