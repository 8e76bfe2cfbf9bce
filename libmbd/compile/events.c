/* libmbd/compile/events.c — guards and fails, the Poincaré section (its
 * independent variables, guess and swaps) and the initial state. */
#include "libmbd/compile/compiler.h"

#include <math.h>
#include <string.h>

#include "libmbd/util/alloc.h"

/* ------------------------------------------- guards, fails, section, init */

int cmp_compile_events(compiler *c, mbd_node **guards, mbd_node **fails)
{
  const mbd_spec *s = c->spec;
  mbd_model *m = c->m;
  int rc, ng = 0;
  *guards = mbd_calloc(s->n_guards + 1, sizeof(mbd_node));
  *fails = mbd_calloc(s->n_fails + 1, sizeof(mbd_node));
  m->fail_names = mbd_calloc(s->n_fails + 1, sizeof(char *));
  if (!*guards || !*fails || !m->fail_names) return mbd_err_set(c->err, MBD_ENOMEM, "out of memory");
  long dup = cmp_first_duplicate(s->fails, s->n_fails, sizeof *s->fails, offsetof(mbd_spec_fail, name));
  if (dup == -2) return mbd_err_set(c->err, MBD_ENOMEM, "out of memory");
  c->allow_state = 1;
  for (size_t i = 0; i < s->n_guards; i++) {
    const mbd_spec_guard *sg = &s->guards[i];
    int ci = mbd_model_find_contact(m, sg->contact);
    mbd_node w;
    if (ci < 0) return cmp_loc_err(c, MBD_ENAME, &sg->loc, "guard on unknown contact '%s'", sg->contact ? sg->contact : "");
    if ((rc = cmp_parse(c, sg->when, &sg->loc, "when", &w))) return rc;
    if (m->contacts[ci].guard >= 0) {   /* several guards on one contact: all must hold */
      int k = m->contacts[ci].guard;
      (*guards)[k] = mbd_sym_binary(c->g, MBD_OP_AND, (*guards)[k], w);
    } else {
      m->contacts[ci].guard = ng;
      (*guards)[ng++] = w;
    }
  }
  m->n_guards = ng;
  for (size_t i = 0; i < s->n_fails; i++) {
    const mbd_spec_fail *sf = &s->fails[i];
    if ((long)i == dup)
      return cmp_loc_err(c, MBD_ENAME, &sf->loc, "duplicate fail name '%s'", sf->name);
    if ((rc = cmp_parse(c, sf->when, &sf->loc, "when", &(*fails)[i]))) return rc;
    m->fail_names[i] = mbd_strdup(sf->name);
    m->n_fails = (int)i + 1;   /* so that mbd_model_free releases what is copied */
    if (!m->fail_names[i]) return mbd_err_set(c->err, MBD_ENOMEM, "out of memory");
  }
  m->n_fails = (int)s->n_fails;
  return cmp_graph_status(c);
}

/* The section's guess: expressions of parameters, separated by commas at
 * parenthesis depth 0, one per independent variable. */
static int parse_guess(compiler *c, const char *text, const mbd_loc *loc)
{
  mbd_section *sec = &c->m->section;
  const char *p = text, *start = text;
  int depth = 0, k = 0, rc;
  char buf[1024];
  sec->guess = mbd_calloc((size_t)sec->n_indep + 1, sizeof(double));
  if (!sec->guess) return mbd_err_set(c->err, MBD_ENOMEM, "out of memory");
  c->allow_state = 0;
  for (;; p++) {
    if (*p == '(') depth++;
    else if (*p == ')') depth--;
    if (*p == '\0' || (*p == ',' && depth == 0)) {
      size_t len = (size_t)(p - start);
      mbd_node e;
      double v;
      if (k >= sec->n_indep)
        return cmp_loc_err(c, MBD_ESCHEMA, loc, "guess=\"%s\": more values than the %d independent variables",
                       text, sec->n_indep);
      if (len >= sizeof buf) return cmp_loc_err(c, MBD_ELIMIT, loc, "guess: value too long");
      memcpy(buf, start, len);
      buf[len] = '\0';
      if ((rc = cmp_parse(c, buf, loc, "guess", &e)) || (rc = cmp_eval_default(c, e, &v))) return rc;
      if (!isfinite(v)) return cmp_loc_err(c, MBD_EMODEL, loc, "guess: value %d is not finite", k + 1);
      sec->guess[k++] = v;
      if (*p == '\0') break;
      start = p + 1;
    }
  }
  if (k != sec->n_indep)
    return cmp_loc_err(c, MBD_ESCHEMA, loc, "guess=\"%s\": %d values for %d independent variables", text, k,
                   sec->n_indep);
  sec->has_guess = 1;
  return MBD_OK;
}

int cmp_compile_section(compiler *c)
{
  const mbd_spec *s = c->spec;
  mbd_model *m = c->m;
  mbd_section *sec = &m->section;
  const mbd_spec_section *ss = &s->section;
  sec->swap_q = mbd_calloc((size_t)m->nq + 1, sizeof(int));
  sec->swap_c = mbd_calloc((size_t)m->nc + 1, sizeof(int));
  sec->neg_q = mbd_calloc((size_t)m->nq + 1, 1);
  if (!sec->swap_q || !sec->swap_c || !sec->neg_q) return mbd_err_set(c->err, MBD_ENOMEM, "out of memory");
  for (int i = 0; i < m->nq; i++) sec->swap_q[i] = i;
  for (int i = 0; i < m->nc; i++) sec->swap_c[i] = i;
  if (!s->has_section) return MBD_OK;
  sec->present = 1;
  sec->line = ss->loc.line;
  sec->after = mbd_model_find_contact(m, ss->after);
  if (sec->after < 0)
    return cmp_loc_err(c, MBD_ENAME, &ss->loc, "section after unknown contact '%s'", ss->after ? ss->after : "");
  sec->indep = mbd_calloc(ss->n_independent + 1, sizeof(int));
  if (!sec->indep) return mbd_err_set(c->err, MBD_ENOMEM, "out of memory");
  for (size_t i = 0; i < ss->n_independent; i++) {
    int k = mbd_model_find_state(m, ss->independent[i]);
    if (k < 0)
      return cmp_loc_err(c, MBD_ENAME, &ss->loc, "independent variable '%s' is not a coordinate or rate",
                     ss->independent[i]);
    for (int j = 0; j < sec->n_indep; j++)
      if (sec->indep[j] == k)
        return cmp_loc_err(c, MBD_ENAME, &ss->loc, "independent variable '%s' listed twice", ss->independent[i]);
    sec->indep[sec->n_indep++] = k;
  }
  if (ss->guess) {
    int rc = parse_guess(c, ss->guess, &ss->loc);
    if (rc) return rc;
  }
  for (size_t i = 0; i < ss->n_swaps; i++) {
    const mbd_spec_swap *sw = &ss->swaps[i];
    int qa = mbd_model_find_q(m, sw->a), qb = mbd_model_find_q(m, sw->b);
    int ca = mbd_model_find_contact(m, sw->a), cb = mbd_model_find_contact(m, sw->b);
    if (qa >= 0 && qb >= 0) {
      if (sec->swap_q[qa] != qa || sec->swap_q[qb] != qb)
        return cmp_loc_err(c, MBD_ENAME, &sw->loc, "coordinate swapped twice");
      sec->swap_q[qa] = qb;
      sec->swap_q[qb] = qa;
    } else if (ca >= 0 && cb >= 0) {
      if (sec->swap_c[ca] != ca || sec->swap_c[cb] != cb)
        return cmp_loc_err(c, MBD_ENAME, &sw->loc, "contact swapped twice");
      if (m->contacts[ca].kind != m->contacts[cb].kind)
        return cmp_loc_err(c, MBD_EMODEL, &sw->loc, "cannot swap contacts of different kinds");
      if (m->contacts[ca].n_anchor != m->contacts[cb].n_anchor)
        return cmp_loc_err(c, MBD_EMODEL, &sw->loc,
                           "cannot swap contacts '%s' (%d anchors) and '%s' (%d anchors): the "
                           "relabelling exchanges their footholds one for one",
                           sw->a, m->contacts[ca].n_anchor, sw->b, m->contacts[cb].n_anchor);
      sec->swap_c[ca] = cb;
      sec->swap_c[cb] = ca;
    } else if ((qa < 0 && ca < 0) || (qb < 0 && cb < 0)) {
      const char *u = qa < 0 && ca < 0 ? sw->a : sw->b;
      return cmp_loc_err(c, MBD_ENAME, &sw->loc, "swap: unknown name '%s' (not a coordinate or contact)",
                     u ? u : "");
    } else {
      return cmp_loc_err(c, MBD_ENAME, &sw->loc,
                     "swap '%s' '%s': both must name coordinates or both contacts",
                     sw->a ? sw->a : "", sw->b ? sw->b : "");
    }
  }
  /* negate: coordinates (their rates follow), dependent ones included — a
   * map of several steps goes on from the relabelled state itself, so every
   * coordinate must be mirrored, not only those the completion keeps */
  for (size_t i = 0; i < ss->n_negate; i++) {
    const char *nm = ss->negate[i];
    size_t len = strlen(nm);
    int q = mbd_model_find_q(m, nm);
    if (q < 0 && len > 1 && nm[len - 1] == '\'' && mbd_model_find_state(m, nm) >= 0)
      return cmp_loc_err(c, MBD_ENAME, &ss->loc,
                         "negate: '%s' is a rate; name the coordinate '%.*s' (its rate is negated with it)",
                         nm, (int)(len - 1), nm);
    if (q < 0)
      return cmp_loc_err(c, MBD_ENAME, &ss->loc, "negate: unknown coordinate '%s'%s", nm,
                         mbd_model_find_contact(m, nm) >= 0
                             ? " (a contact: its lateral anchor is negated by the mirror anyway)"
                             : "");
    if (sec->neg_q[q])
      return cmp_loc_err(c, MBD_ENAME, &ss->loc, "negate: coordinate '%s' listed twice", nm);
    sec->neg_q[q] = 1;
    sec->n_negate++;
  }
  return MBD_OK;
}

int cmp_compile_initial(compiler *c, mbd_node *init_out)
{
  const mbd_spec *s = c->spec;
  mbd_model *m = c->m;
  const mbd_spec_initial *si = &s->initial;
  int nq = m->nq, rc;
  m->init_active = mbd_calloc((size_t)m->nc + 1, 1);
  m->init_touching = mbd_calloc((size_t)m->nc + 1, 1);
  m->init_has_value = mbd_calloc((size_t)nq + 1, 1);
  m->init_has_rate = mbd_calloc((size_t)nq + 1, 1);
  if (!m->init_active || !m->init_touching || !m->init_has_value || !m->init_has_rate)
    return mbd_err_set(c->err, MBD_ENOMEM, "out of memory");
  for (int i = 0; i < nq; i++) {
    init_out[i] = c->q[i];
    init_out[nq + i] = c->qd[i];
  }
  if (!s->has_initial) return MBD_OK;
  c->allow_state = 1;
  for (size_t i = 0; i < si->n_active; i++) {
    int k = mbd_model_find_contact(m, si->active[i]);
    if (k < 0) return cmp_loc_err(c, MBD_ENAME, &si->loc, "active: unknown contact '%s'", si->active[i]);
    m->init_active[k] = 1;
  }
  for (size_t i = 0; i < si->n_touching; i++) {
    int k = mbd_model_find_contact(m, si->touching[i]);
    if (k < 0) return cmp_loc_err(c, MBD_ENAME, &si->loc, "touching: unknown contact '%s'", si->touching[i]);
    if (m->init_active[k])
      return cmp_loc_err(c, MBD_EMODEL, &si->loc, "contact '%s' is both active and touching", si->touching[i]);
    m->init_touching[k] = 1;
  }
  for (size_t i = 0; i < si->n_coords; i++) {
    const mbd_spec_init_coord *ic = &si->coords[i];
    int k = mbd_model_find_q(m, ic->name);
    if (k < 0) return cmp_loc_err(c, MBD_ENAME, &ic->loc, "unknown coordinate '%s'", ic->name ? ic->name : "");
    if (m->init_has_value[k] || m->init_has_rate[k])
      return cmp_loc_err(c, MBD_ENAME, &ic->loc, "coordinate '%s' given twice", ic->name);
    if (ic->value) {
      if ((rc = cmp_parse(c, ic->value, &ic->loc, "value", &init_out[k]))) return rc;
      if (mbd_sym_depends(c->g, init_out[k], c->q[k]))
        return cmp_loc_err(c, MBD_ENAME, &ic->loc, "initial value of '%s' refers to itself", ic->name);
      m->init_has_value[k] = 1;
    }
    if (ic->rate) {
      if ((rc = cmp_parse(c, ic->rate, &ic->loc, "rate", &init_out[nq + k]))) return rc;
      if (mbd_sym_depends(c->g, init_out[nq + k], c->qd[k]))
        return cmp_loc_err(c, MBD_ENAME, &ic->loc, "initial rate of '%s' refers to itself", ic->name);
      m->init_has_rate[k] = 1;
    }
  }
  return cmp_graph_status(c);
}
