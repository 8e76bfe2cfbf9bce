/* libmbd/compile/compile.c — from the spec to the immutable mbd_model: the
 * driver mbd_compile, which runs the passes (libmbd/compile/compiler.h
 * lists them and their files) and lays the results out in the tapes; the
 * model's release, --set values, and the lookups by name.
 *
 * Nothing here knows what a walker is: bodies, joints, masses, contacts and
 * force elements are generic; the names come only from the model file. */
#include "libmbd/compile/model.h"

#include "libmbd/compile/compiler.h"

#include <stddef.h>
#include <stdio.h>
#include <string.h>
#include <time.h>

#include "libmbd/util/alloc.h"
#include "libmbd/xml/xml.h"

/* -------------------------------------------------------------- driver */

static mbd_tape *make_tape(compiler *c, size_t n_out, const mbd_node *out, const mbd_node *in)
{
  mbd_err e;
  mbd_tape *t = mbd_tape_compile(c->g, (size_t)c->m->nin, in, n_out, out, &e);
  if (!t) mbd_err_set(c->err, e.code, "%s: %s", c->spec->file ? c->spec->file : "model", e.msg);
  return t;
}

static double now_seconds(void)
{
  struct timespec ts;
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

mbd_model *mbd_compile(const mbd_spec *spec, mbd_err *err)
{
  compiler cc, *c = &cc;
  mbd_model *m;
  int rc = MBD_OK, nq = 0;
  mbd_node *gc = NULL, *guards = NULL, *fails = NULL, *in = NULL, *out = NULL, *init = NULL;
  cmp_tmt e = {0};
  double t0 = now_seconds();
  char buf[MBD_SYM_MAX_NAME + 8];

  memset(c, 0, sizeof *c);
  mbd_err_clear(err);
  if (!spec) {
    mbd_err_set(err, MBD_EINVAL, "no model spec");
    return NULL;
  }
  c->spec = spec;
  c->err = err;
  m = c->m = mbd_calloc(1, sizeof *m);
  c->g = mbd_sym_alloc();
  if (!m || !c->g) {
    mbd_err_set(err, MBD_ENOMEM, "out of memory");
    goto fail;
  }
  m->name = mbd_strdup(spec->name ? spec->name : "model");
  m->file = mbd_strdup(spec->file ? spec->file : "model");
  if (!m->name || !m->file) { rc = mbd_err_set(err, MBD_ENOMEM, "out of memory"); goto fail; }

  for (size_t b = 0; b < spec->n_bodies; b++) nq += (int)spec->bodies[b].n_joints;
  m->nq = nq;
  {
    size_t cap = spec->n_params + (size_t)nq * 2 + 1;
    c->names = mbd_calloc(cap, sizeof *c->names);
    for (c->name_cap = 16; c->name_cap < 2 * cap; c->name_cap *= 2)
      ;
    c->name_tab = mbd_malloc(c->name_cap * sizeof *c->name_tab);
    if (c->name_tab) memset(c->name_tab, 0xff, c->name_cap * sizeof *c->name_tab);
    else c->name_cap = 0;
  }
  c->q = mbd_calloc((size_t)nq + 1, sizeof(mbd_node));
  c->qd = mbd_calloc((size_t)nq + 1, sizeof(mbd_node));
  c->anchor = mbd_calloc(spec->n_contacts + 1, sizeof(mbd_node));
  m->q_names = mbd_calloc((size_t)nq + 1, sizeof(char *));
  if (!c->names || !c->name_tab || !c->q || !c->qd || !c->anchor || !m->q_names) {
    rc = mbd_err_set(err, MBD_ENOMEM, "out of memory");
    goto fail;
  }
  if ((rc = cmp_compile_params(c))) goto fail;

  /* generalised coordinates: one per joint, named by the joint */
  {
    int iq = 0;
    for (size_t b = 0; b < spec->n_bodies; b++)
      for (size_t k = 0; k < spec->bodies[b].n_joints; k++, iq++) {
        const mbd_spec_joint *sj = &spec->bodies[b].joints[k];
        size_t len = sj->name ? strlen(sj->name) : 0;
        if (len == 0 || len > MBD_SYM_MAX_NAME) {
          rc = cmp_loc_err(c, MBD_ESCHEMA, &sj->loc, "joint name missing or too long");
          goto fail;
        }
        if (strchr(sj->name, '\'')) {
          rc = cmp_loc_err(c, MBD_ESCHEMA, &sj->loc, "joint name '%s' may not contain a prime", sj->name);
          goto fail;
        }
        if ((rc = cmp_add_name(c, sj->name, NAME_COORD, iq, &sj->loc))) goto fail;
        snprintf(buf, sizeof buf, "%s'", sj->name);
        m->q_names[iq] = mbd_strdup(sj->name);
        if (!m->q_names[iq]) { rc = mbd_err_set(err, MBD_ENOMEM, "out of memory"); goto fail; }
        c->q[iq] = mbd_sym_var(c->g, sj->name);
        c->qd[iq] = mbd_sym_var(c->g, buf);
      }
    /* rate names "q'" share the coordinate's entry with kind RATE */
    for (int i = 0; i < nq; i++) {
      const char *rn = mbd_sym_var_name(c->g, mbd_sym_var_index(c->g, c->qd[i]));
      const name_entry *dup = rn ? cmp_find_name(c, rn) : NULL;
      if (dup && dup->kind == NAME_PARAM) {   /* a parameter named "q'" would shadow the rate */
        rc = cmp_loc_err(c, MBD_ENAME, &spec->params[dup->index].loc,
                     "duplicate name '%s' (the rate of coordinate '%s')", rn, m->q_names[i]);
        goto fail;
      }
      cmp_name_insert(c, rn, NAME_RATE, i);
    }
  }
  for (size_t i = 0; i < spec->n_contacts; i++) {
    snprintf(buf, sizeof buf, "@anchor%zu", i);   /* not a parsable name */
    c->anchor[i] = mbd_sym_var(c->g, buf);
  }
  if ((rc = cmp_graph_status(c))) goto fail;

  m->nc = (int)spec->n_contacts;
  m->nin = 2 * nq + m->np + m->nc;
  if ((rc = cmp_compile_bodies(c))) goto fail;
  if ((rc = cmp_compile_contacts(c, &gc))) goto fail;
  /* D is stored dense (ncomp × nq outputs of the dynamics tape): refuse
   * what the tape would refuse before building and allocating it */
  if ((size_t)m->ncomp * (size_t)nq > (size_t)MBD_TAPE_MAX_INSTR) {
    rc = mbd_err_set(err, MBD_ELIMIT,
                     "%s: %d constraint components x %d coordinates = %zu constraint Jacobian entries, "
                     "more than a tape's %d outputs",
                     spec->file ? spec->file : "model", m->ncomp, nq, (size_t)m->ncomp * (size_t)nq,
                     MBD_TAPE_MAX_INSTR);
    goto fail;
  }

  e.fbar = mbd_calloc((size_t)nq + 1, sizeof(mbd_node));
  e.D = mbd_calloc((size_t)m->ncomp * nq + 1, sizeof(mbd_node));
  e.D2 = mbd_calloc((size_t)m->ncomp + 1, sizeof(mbd_node));
  if (!e.fbar || !e.D || !e.D2) { rc = mbd_err_set(err, MBD_ENOMEM, "out of memory"); goto fail; }
  if ((rc = cmp_compile_tmt(c, gc, &e))) goto fail;
  if ((rc = cmp_compile_events(c, &guards, &fails))) goto fail;
  if ((rc = cmp_compile_section(c))) goto fail;
  init = mbd_calloc(2 * (size_t)nq + 1, sizeof(mbd_node));
  if (!init) { rc = mbd_err_set(err, MBD_ENOMEM, "out of memory"); goto fail; }
  if ((rc = cmp_compile_initial(c, init))) goto fail;

  /* M̄ pattern: structurally non-zero lower entries, CSC (from cmp_compile_tmt) */
  m->mbar_colptr = e.mbar_colptr;
  m->mbar_rowidx = e.mbar_rowidx;
  m->mbar_nnz = e.mbar_nnz;
  e.mbar_colptr = e.mbar_rowidx = NULL;

  /* tape inputs: [q | qd | p | anchor] */
  in = mbd_calloc((size_t)m->nin + 1, sizeof(mbd_node));
  {
    size_t nout = (size_t)m->mbar_nnz + nq + (size_t)m->ncomp * (nq + 2) + 2 + m->n_guards + m->n_fails;
    size_t ndraw = 3 * (size_t)m->nbody + 3 * (size_t)m->nc + 2 * c->ndm;
    if (ndraw > nout) nout = ndraw;
    out = mbd_calloc(nout + 1, sizeof(mbd_node));
  }
  if (!in || !out) { rc = mbd_err_set(err, MBD_ENOMEM, "out of memory"); goto fail; }
  for (int i = 0; i < nq; i++) {
    in[i] = c->q[i];
    in[nq + i] = c->qd[i];
  }
  for (int i = 0; i < m->np; i++) in[2 * nq + i] = c->pvar[i];
  for (int i = 0; i < m->nc; i++) in[2 * nq + m->np + i] = c->anchor[i];

  {
    int n = 0, ncomp = m->ncomp;
    m->dyn.mbar = n;
    for (int j = 0; j < nq; j++)
      for (int k = m->mbar_colptr[j]; k < m->mbar_colptr[j + 1]; k++)
        out[n++] = e.mbar[k];
    m->dyn.fbar = n;
    for (int j = 0; j < nq; j++) out[n++] = e.fbar[j];
    m->dyn.g = n;
    for (int i = 0; i < ncomp; i++) out[n++] = gc[i];
    m->dyn.D = n;
    for (int i = 0; i < ncomp * nq; i++) out[n++] = e.D[i];
    m->dyn.D2 = n;
    for (int i = 0; i < ncomp; i++) out[n++] = e.D2[i];
    m->dyn.n = n;
    if (mbd_sym_size(c->g, (size_t)n, out, &m->nodes_dag, &m->nodes_tree) != MBD_OK) {
      rc = mbd_err_set(err, MBD_ENOMEM, "out of memory");
      goto fail;
    }
    if (!(m->tape_dyn = make_tape(c, (size_t)n, out, in))) { rc = err ? err->code : MBD_ENOMEM; goto fail; }
    /* positions only: g and D, laid out contiguously at dyn.g */
    if (!(m->tape_pos = make_tape(c, (size_t)ncomp * (nq + 1), out + m->dyn.g, in))) {
      rc = err ? err->code : MBD_ENOMEM;
      goto fail;
    }
    n = 0;
    m->aux.kinetic = n;
    out[n++] = e.kin;
    m->aux.potential = n;
    out[n++] = e.pot;
    m->aux.guards = n;
    for (int i = 0; i < m->n_guards; i++) out[n++] = guards[i];
    m->aux.fails = n;
    for (int i = 0; i < m->n_fails; i++) out[n++] = fails[i];
    m->aux.n = n;
    if (!(m->tape_aux = make_tape(c, (size_t)n, out, in))) { rc = err ? err->code : MBD_ENOMEM; goto fail; }
    if (!(m->tape_fail = make_tape(c, (size_t)m->n_fails, out + m->aux.fails, in))) {
      rc = err ? err->code : MBD_ENOMEM;
      goto fail;
    }
    if (!(m->tape_init = make_tape(c, 2 * (size_t)nq, init, in))) { rc = err ? err->code : MBD_ENOMEM; goto fail; }
    /* drawing: body frames, contact circles, masses */
    n = 0;
    for (int b = 0; b < m->nbody; b++) {
      out[n++] = c->ox[b];
      out[n++] = c->oy[b];
      out[n++] = c->th[b];
    }
    m->draw_contacts = n;
    for (int k = 0; k < 3 * m->nc; k++) out[n++] = c->dc[k];
    m->draw_masses = n;
    for (size_t k = 0; k < 2 * c->ndm; k++) out[n++] = c->dm[k];
    m->n_draw = n;
    m->n_masses = (int)c->ndm;
    m->mass_body = mbd_calloc(c->ndm + 1, sizeof(int));
    m->mass_value = mbd_calloc(c->ndm + 1, sizeof(double));
    if (!m->mass_body || !m->mass_value) { rc = mbd_err_set(err, MBD_ENOMEM, "out of memory"); goto fail; }
    for (size_t k = 0; k < c->ndm; k++) {
      m->mass_body[k] = c->dm_body[k];
      m->mass_value[k] = c->dm_mass[k];
    }
    if (!(m->tape_draw = make_tape(c, (size_t)n, out, in))) { rc = err ? err->code : MBD_ENOMEM; goto fail; }
  }
  m->nx = (int)c->nx;
  m->graph_nodes = mbd_sym_node_count(c->g);
  m->tape_dyn_instr = mbd_tape_n_instr(m->tape_dyn);
  if ((rc = cmp_check_mass_matrix(c))) goto fail;
  m->gen_seconds = now_seconds() - t0;
  goto cleanup;

fail:
  if (rc == MBD_OK) rc = err && err->code ? err->code : MBD_ENOMEM;
  if (err && err->code == MBD_OK) mbd_err_set(err, rc, "%s", mbd_strerror(rc));
  mbd_model_free(m);
  m = NULL;
cleanup:
  mbd_free(gc);
  mbd_free(guards);
  mbd_free(fails);
  mbd_free(in);
  mbd_free(out);
  mbd_free(init);
  mbd_free(e.mbar);
  mbd_free(e.mbar_colptr);
  mbd_free(e.mbar_rowidx);
  mbd_free(e.fbar);
  mbd_free(e.D);
  mbd_free(e.D2);
  mbd_free(c->param_expr);
  mbd_free(c->param_value);
  mbd_free(c->param_leaf);
  mbd_free(c->defvals);
  mbd_free(c->q);
  mbd_free(c->qd);
  mbd_free(c->anchor);
  mbd_free(c->pvar);
  mbd_free(c->names);
  mbd_free(c->name_tab);
  mbd_free(c->ox);
  mbd_free(c->oy);
  mbd_free(c->th);
  mbd_free(c->x);
  mbd_free(c->mx);
  mbd_free(c->x_kind);
  mbd_free(c->x_body);
  mbd_free(c->gc_body);
  mbd_free(c->gc_q);
  mbd_free(c->dm);
  mbd_free(c->dm_body);
  mbd_free(c->dm_mass);
  mbd_free(c->dc);
  mbd_sym_free(c->g);
  return m;
}

static void free_strv(char **v, int n)
{
  if (!v) return;
  for (int i = 0; i < n; i++) mbd_free(v[i]);
  mbd_free(v);
}

void mbd_model_free(mbd_model *m)
{
  if (!m) return;
  mbd_free(m->name);
  mbd_free(m->file);
  free_strv(m->q_names, m->nq);
  free_strv(m->p_names, m->np);
  free_strv(m->p_units, m->np);
  free_strv(m->p_desc, m->np);
  mbd_free(m->p_default);
  if (m->contacts)
    for (int i = 0; i < m->nc; i++) mbd_free(m->contacts[i].name);
  mbd_free(m->contacts);
  if (m->bodies)
    for (int i = 0; i < m->nbody; i++) mbd_free(m->bodies[i].name);
  mbd_free(m->bodies);
  free_strv(m->fail_names, m->n_fails);
  mbd_free(m->section.indep);
  mbd_free(m->section.swap_q);
  mbd_free(m->section.swap_c);
  mbd_free(m->init_active);
  mbd_free(m->init_touching);
  mbd_free(m->init_has_value);
  mbd_free(m->init_has_rate);
  mbd_free(m->mbar_colptr);
  mbd_free(m->mbar_rowidx);
  mbd_tape_free(m->tape_dyn);
  mbd_tape_free(m->tape_pos);
  mbd_tape_free(m->tape_aux);
  mbd_tape_free(m->tape_fail);
  mbd_tape_free(m->tape_init);
  mbd_tape_free(m->tape_draw);
  mbd_free(m->mass_body);
  mbd_free(m->mass_value);
  mbd_free(m->section.guess);
  mbd_free(m);
}

/* a --set value may name the model's parameters only */
static int set_resolve(void *ctx, mbd_sym *g, const char *name, mbd_node *out)
{
  const mbd_spec *s = ctx;
  for (size_t k = 0; k < s->n_params; k++)
    if (s->params[k].name && strcmp(s->params[k].name, name) == 0) {
      *out = mbd_sym_var(g, name);
      return 0;
    }
  return 1;
}

int mbd_spec_apply_sets(mbd_spec *s, size_t n_set, const char *const *set, mbd_err *err)
{
  for (size_t i = 0; i < n_set; i++) {
    const char *eq = strchr(set[i], '=');
    char name[256];
    size_t len;
    if (!eq || eq == set[i] || !eq[1])
      return mbd_err_set(err, MBD_EINVAL, "--set %s: expected name=value", set[i]);
    len = (size_t)(eq - set[i]);
    if (len >= sizeof name) len = sizeof name - 1;
    memcpy(name, set[i], len);
    name[len] = '\0';
    if (mbd_spec_set_param(s, name, eq + 1, err) != MBD_OK) return mbd_err_prefix(err, "--set %s: ", set[i]);
    for (size_t k = 0; k < s->n_params; k++) {
      mbd_spec_param *sp = &s->params[k];
      if (!sp->name || strcmp(sp->name, name) != 0) continue;
      /* an error in the new value is reported at the param's line, saying
       * that the value came from the command line, not from the file */
      sp->loc.element = "param (value from --set)";
      /* the value is an expression of the parameters: checked here, so
       * that a bad value is told from a bad model file */
      mbd_sym *g = mbd_sym_alloc();
      if (!g) return mbd_err_set(err, MBD_ENOMEM, "out of memory checking --set %s", set[i]);
      mbd_node r = mbd_sym_parse(g, eq + 1, set_resolve, s, NULL, err);
      mbd_sym_free(g);
      if (r == MBD_NODE_ERR)
        return mbd_err_prefix(err, "%s:%d: element %s: attribute value=\"%s\": ", sp->loc.file ? sp->loc.file : "model",
                              sp->loc.line, sp->loc.element, eq + 1);
    }
  }
  return MBD_OK;
}

mbd_model *mbd_model_load(const char *path, size_t n_set, const char *const *set, mbd_err *err)
{
  mbd_spec *s = mbd_xml_load(path, err);
  mbd_model *m = NULL;
  if (!s) return NULL;
  if (mbd_spec_apply_sets(s, n_set, set, err) == MBD_OK) m = mbd_compile(s, err);
  mbd_spec_free(s);
  return m;
}

int mbd_model_find_q(const mbd_model *m, const char *name)
{
  if (!name) return -1;
  for (int i = 0; i < m->nq; i++)
    if (m->q_names[i] && strcmp(m->q_names[i], name) == 0) return i;
  return -1;
}

int mbd_model_find_p(const mbd_model *m, const char *name)
{
  if (!name) return -1;
  for (int i = 0; i < m->np; i++)
    if (strcmp(m->p_names[i], name) == 0) return i;
  return -1;
}

int mbd_model_find_contact(const mbd_model *m, const char *name)
{
  if (!name || !m->contacts) return -1;
  for (int i = 0; i < m->nc; i++)
    if (m->contacts[i].name && strcmp(m->contacts[i].name, name) == 0) return i;
  return -1;
}

int mbd_model_find_state(const mbd_model *m, const char *name)
{
  size_t len;
  char buf[MBD_SYM_MAX_NAME + 2];
  if (!name) return -1;
  len = strlen(name);
  if (len > 1 && name[len - 1] == '\'' && len <= MBD_SYM_MAX_NAME + 1) {
    int k;
    memcpy(buf, name, len - 1);
    buf[len - 1] = '\0';
    k = mbd_model_find_q(m, buf);
    return k < 0 ? -1 : m->nq + k;
  }
  return mbd_model_find_q(m, name);
}

const char *mbd_model_state_name(const mbd_model *m, int i, char *buf, size_t size)
{
  if (i < m->nq) snprintf(buf, size, "%s", m->q_names[i]);
  else snprintf(buf, size, "%s'", m->q_names[i - m->nq]);
  return buf;
}
