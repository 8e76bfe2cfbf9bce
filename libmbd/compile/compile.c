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
  mbd_node *gc = NULL, *guards = NULL, *fails = NULL, *init = NULL;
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
  c->dim = spec->dim == 3 ? 3 : 2;
  m = c->m = mbd_calloc(1, sizeof *m);
  c->g = mbd_sym_alloc();
  if (!m || !c->g) {
    mbd_err_set(err, MBD_ENOMEM, "out of memory");
    goto fail;
  }
  m->name = mbd_strdup(spec->name ? spec->name : "model");
  m->file = mbd_strdup(spec->file ? spec->file : "model");
  if (!m->name || !m->file) { rc = mbd_err_set(err, MBD_ENOMEM, "out of memory"); goto fail; }
  m->dim = c->dim;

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
  c->anchor = mbd_calloc(2 * spec->n_contacts + 1, sizeof(mbd_node));
  c->floor = mbd_calloc(spec->n_contacts + 1, sizeof(mbd_node));
  m->q_names = mbd_calloc((size_t)nq + 1, sizeof(char *));
  if (!c->names || !c->name_tab || !c->q || !c->qd || !c->anchor || !c->floor || !m->q_names) {
    rc = mbd_err_set(err, MBD_ENOMEM, "out of memory");
    goto fail;
  }
  if ((rc = cmp_compile_params(c))) goto fail;

  if ((rc = cmp_compile_coords(c))) goto fail;
  for (size_t i = 0; i < spec->n_contacts; i++) {
    snprintf(buf, sizeof buf, "@anchor%zu", i);   /* not a parsable name */
    c->anchor[i] = mbd_sym_var(c->g, buf);
    snprintf(buf, sizeof buf, "@floor%zu", i);   /* not a parsable name */
    c->floor[i] = mbd_sym_var(c->g, buf);
  }
  if ((rc = cmp_graph_status(c))) goto fail;

  m->nc = (int)spec->n_contacts;
  if ((rc = cmp_compile_bodies(c))) goto fail;
  if ((rc = cmp_compile_contacts(c, &gc))) goto fail;
  /* the contacts counted their anchors; one floor level per contact */
  m->nin = 2 * nq + m->np + m->n_anchor + m->nc;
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

  if ((rc = cmp_compile_tapes(c, &e, gc, guards, fails, init))) goto fail;
  m->nx = (int)c->nx;
  m->graph_nodes = mbd_sym_node_count(c->g);
  m->tape_dyn_instr = mbd_tape_n_instr(m->tape_dyn);
  if ((rc = cmp_check_mass_matrix(c))) goto fail;
  if ((rc = cmp_compile_reduced(c, &e, gc))) goto fail;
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
  mbd_free(c->floor);
  mbd_free(c->pvar);
  mbd_free(c->names);
  mbd_free(c->name_tab);
  mbd_free(c->ox);
  mbd_free(c->oy);
  mbd_free(c->th);
  mbd_free(c->oz);
  mbd_free(c->R);
  mbd_free(c->w);
  mbd_free(c->spin);
  mbd_free(c->Rs);
  mbd_free(c->ws);
  mbd_free(c->wf);
  mbd_free(c->sa);
  mbd_free(c->planar);
  mbd_free(c->x_blk);
  mbd_free(c->x_iw);
  mbd_free(c->x_wf);
  mbd_free(c->x);
  mbd_free(c->mx);
  mbd_free(c->x_kind);
  mbd_free(c->x_body);
  mbd_free(c->gc_body);
  mbd_free(c->gc_q);
  mbd_free(c->gc_vel);
  mbd_free(c->mu);
  mbd_free(c->dm);
  mbd_free(c->dm_body);
  mbd_free(c->dm_mass);
  mbd_free(c->dc);
  mbd_free(c->dc3);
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
  mbd_free(m->comp_velocity);
  if (m->bodies)
    for (int i = 0; i < m->nbody; i++) mbd_free(m->bodies[i].name);
  mbd_free(m->bodies);
  free_strv(m->fail_names, m->n_fails);
  mbd_free(m->section.indep);
  mbd_free(m->section.swap_q);
  mbd_free(m->section.swap_c);
  mbd_free(m->section.neg_q);
  mbd_free(m->init_active);
  mbd_free(m->init_touching);
  mbd_free(m->init_has_value);
  mbd_free(m->init_has_rate);
  mbd_free(m->q_cyclic);
  mbd_free(m->mbar_colptr);
  mbd_free(m->mbar_rowidx);
  mbd_tape_free(m->tape_dyn);
  mbd_tape_free(m->tape_pos);
  mbd_tape_free(m->tape_aux);
  mbd_tape_free(m->tape_fail);
  mbd_tape_free(m->tape_init);
  mbd_tape_free(m->tape_draw);
  for (int k = 0; k < m->n_red; k++) {
    mbd_free(m->red[k].qi);
    mbd_free(m->red[k].qdep);
    mbd_free(m->red[k].rows);
    mbd_tape_free(m->red[k].tape);
    mbd_tape_free(m->red[k].tape_check);
    mbd_tape_free(m->red[k].tape_pos);
    mbd_tape_free(m->red[k].tape_tan);
    mbd_tape_free(m->red[k].tape_stage);
  }
  mbd_free(m->red);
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
