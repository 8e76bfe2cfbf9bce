/* tests/bench/gen_models.h — model XML generators for two growing families,
 * shared by tests/test_backends.c and tests/bench/bench_star.c:
 *
 *   star   a hip body with slide joints xh, yh (and optionally a hinge th)
 *          and N legs hanging from it, each a body with a hinge phiK, an
 *          inertial (mass, inertia, CoM offset; different on every leg) and,
 *          for the first nfeet legs, a circular foot footK.  In relative
 *          coordinates M̄ is an arrowhead ("star"): the hip coordinates are
 *          coupled to every leg, the legs are otherwise diagonal.
 *   chain  an N-link planar pendulum hanging from the world: link K+1 is a
 *          body nested in link K at the end of link K (pos "0, -l"), each with
 *          a hinge phiK and an inertial.  M̄ is dense.
 *
 *   pchain a parameter chain: n parameters, p1 = 1.37 and
 *          p_k = p_{k-1} * 1.0001 + 0.5, each defined in terms of the one
 *          before; with `reverse` written p_n first, so that every value
 *          uses a parameter defined further down (the order that made the
 *          old resolution cubic).  One body hangs from the world on a hinge
 *          q with mass p_n at distance 1 and inertia 0.01, so M̄ = p_n + 0.01.
 *
 * Files follow doc/model-format.md (the compass walker models/compass.xml is
 * nearly the star with N = 2, no hip hinge, two feet; it has no hip mass). */
#ifndef MBD_TESTS_BENCH_GEN_MODELS_H
#define MBD_TESTS_BENCH_GEN_MODELS_H

#include <stdio.h>

/* Write the models to an open stream; 0 on success, -1 on a write error. */
int gen_star(FILE *f, int nlegs, int hip_hinge, int nfeet);
int gen_chain(FILE *f, int nlinks);
int gen_pchain(FILE *f, int nparams, int reverse);
/* The value of p_n in double, computed as the tapes compute it. */
double gen_pchain_value(int nparams);

/* The same into dir/name (name e.g. "star-40.xml"); returns a malloc'ed
 * path, or NULL (message on stderr). */
char *gen_star_file(const char *dir, int nlegs, int hip_hinge, int nfeet);
char *gen_chain_file(const char *dir, int nlinks);

/* A fresh private directory under $TMPDIR (or /tmp), malloc'ed; NULL on
 * failure.  gen_rmdir removes the regular files in it, then the directory. */
char *gen_tmpdir(const char *tag);
void gen_rmdir(const char *dir);

/* Number of lower-triangle entries of the star M̄ as the compiler stores them:
 * the hip columns full except M̄(yh, xh), which is identically 0; the legs
 * diagonal.  4N + 5 with the hip hinge, 3N + 2 without. */
long gen_star_nnz(int nlegs, int hip_hinge);

#endif
