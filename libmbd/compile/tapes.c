/* libmbd/compile/tapes.c — the compiled equations laid out in the model's
 * tapes: dynamics [M̄ | f̄ | g | D | D2] and its positions-only part [g | D],
 * auxiliaries [kinetic | potential | guards | fails | mu], the fails alone, the
 * initial state, and the drawing [body frames | contact circles | masses]
 * (spatial models: | the 3D drawing: body frames, contact shapes, masses);
 * every tape's inputs are [q | qd | p | anchor | floor]. */
#include "libmbd/compile/compiler.h"

#include <string.h>

#include "libmbd/util/alloc.h"

static mbd_tape *make_tape(compiler *c, size_t n_out, const mbd_node *out, const mbd_node *in)
{
  mbd_err e;
  /* the parameters' prefix is hoisted (tape.h): the engine evaluates it when
   * they change */
  size_t p0 = 2 * (size_t)c->m->nq, p1 = p0 + (size_t)c->m->np;
  mbd_tape *t = mbd_tape_compile_split(c->g, (size_t)c->m->nin, in, n_out, out, p0, p1, &e);
  if (!t) mbd_err_set(c->err, e.code, "%s: %s", c->spec->file ? c->spec->file : "model", e.msg);
  return t;
}

/* The coordinates no output of the dynamics (its n outputs in dyn) and no
 * guard depends on: m->q_cyclic. */
static int cyclic_coords(compiler *c, size_t n, mbd_node *dyn, const mbd_node *guards)
{
  mbd_model *m = c->m;
  size_t nr = n + (size_t)m->n_guards;
  int nv = mbd_sym_var_count(c->g), rc;
  mbd_node *roots = mbd_malloc((nr + 1) * sizeof *roots);
  unsigned char *used = mbd_calloc((size_t)nv + 1, 1);
  m->q_cyclic = mbd_calloc((size_t)m->nq + 1, 1);
  if (!roots || !used || !m->q_cyclic) {
    rc = mbd_err_set(c->err, MBD_ENOMEM, "out of memory");
    goto done;
  }
  memcpy(roots, dyn, n * sizeof *roots);
  for (int i = 0; i < m->n_guards; i++) roots[n + (size_t)i] = guards[i];
  if ((rc = mbd_sym_vars_used(c->g, nr, roots, used))) {
    rc = mbd_err_set(c->err, rc, "out of memory");
    goto done;
  }
  for (int j = 0; j < m->nq; j++) m->q_cyclic[j] = !used[mbd_sym_var_index(c->g, c->q[j])];
done:
  mbd_free(roots);
  mbd_free(used);
  return rc;
}

int cmp_compile_tapes(compiler *c, cmp_tmt *e, const mbd_node *gc, const mbd_node *guards,
                      const mbd_node *fails, const mbd_node *init)
{
  mbd_model *m = c->m;
  int nq = m->nq, rc = MBD_OK;
  mbd_node *in = NULL, *out = NULL;

  /* M̄ pattern: structurally non-zero lower entries, CSC (from cmp_compile_tmt) */
  m->mbar_colptr = e->mbar_colptr;
  m->mbar_rowidx = e->mbar_rowidx;
  m->mbar_nnz = e->mbar_nnz;
  e->mbar_colptr = e->mbar_rowidx = NULL;

  /* tape inputs: [q | qd | p | anchor | floor] */
  in = mbd_calloc((size_t)m->nin + 1, sizeof(mbd_node));
  {
    size_t nout = (size_t)m->mbar_nnz + nq + (size_t)m->ncomp * (nq + 2) + 2 + m->n_guards + m->n_fails +
                  m->n_mu;
    size_t ndraw = 3 * (size_t)m->nbody + 3 * (size_t)m->nc + 2 * c->ndm;
    if (c->dim == 3) ndraw += 12 * (size_t)m->nbody + 11 * (size_t)m->nc + 3 * c->ndm;
    if (ndraw > nout) nout = ndraw;
    out = mbd_calloc(nout + 1, sizeof(mbd_node));
  }
  if (!in || !out) { rc = mbd_err_set(c->err, MBD_ENOMEM, "out of memory"); goto done; }
  for (int i = 0; i < nq; i++) {
    in[i] = c->q[i];
    in[nq + i] = c->qd[i];
  }
  for (int i = 0; i < m->np; i++) in[2 * nq + i] = c->pvar[i];
  for (int i = 0; i < m->nc; i++)
    for (int a = 0; a < m->contacts[i].n_anchor; a++)
      in[2 * nq + m->np + m->contacts[i].anchor0 + a] = c->anchor[a * m->nc + i];
  for (int i = 0; i < m->nc; i++) in[2 * nq + m->np + m->n_anchor + i] = c->floor[i];

  {
    int n = 0, ncomp = m->ncomp;
    m->dyn.mbar = n;
    for (int j = 0; j < nq; j++)
      for (int k = m->mbar_colptr[j]; k < m->mbar_colptr[j + 1]; k++)
        out[n++] = e->mbar[k];
    m->dyn.fbar = n;
    for (int j = 0; j < nq; j++) out[n++] = e->fbar[j];
    m->dyn.g = n;
    for (int i = 0; i < ncomp; i++) out[n++] = gc[i];
    m->dyn.D = n;
    for (int i = 0; i < ncomp * nq; i++) out[n++] = e->D[i];
    m->dyn.D2 = n;
    for (int i = 0; i < ncomp; i++) out[n++] = e->D2[i];
    m->dyn.n = n;
    if (mbd_sym_size(c->g, (size_t)n, out, &m->nodes_dag, &m->nodes_tree) != MBD_OK) {
      rc = mbd_err_set(c->err, MBD_ENOMEM, "out of memory");
      goto done;
    }
    if (!(m->tape_dyn = make_tape(c, (size_t)n, out, in))) goto tapefail;
    if ((rc = cyclic_coords(c, (size_t)n, out, guards))) goto done;
    /* positions only: g and D, laid out contiguously at dyn.g */
    if (!(m->tape_pos = make_tape(c, (size_t)ncomp * (nq + 1), out + m->dyn.g, in)))
      goto tapefail;
    n = 0;
    m->aux.kinetic = n;
    out[n++] = e->kin;
    m->aux.potential = n;
    out[n++] = e->pot;
    m->aux.guards = n;
    for (int i = 0; i < m->n_guards; i++) out[n++] = guards[i];
    m->aux.fails = n;
    for (int i = 0; i < m->n_fails; i++) out[n++] = fails[i];
    m->aux.mu = n;
    for (int i = 0; i < m->n_mu; i++) out[n++] = c->mu[i];
    m->aux.n = n;
    if (!(m->tape_aux = make_tape(c, (size_t)n, out, in))) goto tapefail;
    if (!(m->tape_fail = make_tape(c, (size_t)m->n_fails, out + m->aux.fails, in)))
      goto tapefail;
    if (!(m->tape_init = make_tape(c, 2 * (size_t)nq, init, in))) goto tapefail;
    /* drawing: body frames, contact circles, masses (and in
     * a spatial model the 3D drawing after them) */
    n = 0;
    for (int b = 0; b < m->nbody; b++) {
      out[n++] = c->ox[b];
      out[n++] = c->oy[b];
      out[n++] = c->th[b];
    }
    m->draw_contacts = n;
    for (int k = 0; k < 3 * m->nc; k++) out[n++] = c->dc[k];
    m->draw_masses = n;
    for (size_t k = 0; k < c->ndm; k++) {
      out[n++] = c->dm[3 * k];
      out[n++] = c->dm[3 * k + 1];
    }
    m->draw3 = m->draw3_contacts = m->draw3_masses = -1;
    if (c->dim == 3) {
      /* the 3D drawing: body origins and rotations, contact shapes and
       * points, masses */
      m->draw3 = n;
      for (int b = 0; b < m->nbody; b++) {
        cmp_frame f;
        cmp_body_frame(c, b, &f);
        for (int k = 0; k < 3; k++) out[n++] = f.o[k];
        cmp_frame_matrix(c, &f, out + n);
        n += 9;
      }
      m->draw3_contacts = n;
      for (int k = 0; k < 11 * m->nc; k++) out[n++] = c->dc3[k];
      m->draw3_masses = n;
      for (size_t k = 0; k < 3 * c->ndm; k++) out[n++] = c->dm[k];
    }
    m->n_draw = n;
    m->n_masses = (int)c->ndm;
    m->mass_body = mbd_calloc(c->ndm + 1, sizeof(int));
    m->mass_value = mbd_calloc(c->ndm + 1, sizeof(double));
    if (!m->mass_body || !m->mass_value) { rc = mbd_err_set(c->err, MBD_ENOMEM, "out of memory"); goto done; }
    for (size_t k = 0; k < c->ndm; k++) {
      m->mass_body[k] = c->dm_body[k];
      m->mass_value[k] = c->dm_mass[k];
    }
    if (!(m->tape_draw = make_tape(c, (size_t)n, out, in))) goto tapefail;
  }
  goto done;
tapefail:
  /* a tape refused: its error is in c->err */
  rc = c->err && c->err->code ? c->err->code : MBD_ENOMEM;
done:
  mbd_free(in);
  mbd_free(out);
  return rc;
}
