/* libmbd/compile/names.c — the compiler's name table (parameters,
 * coordinates and their rates; reserved names refused), the parser callback
 * that resolves names, and parsing and evaluating attribute expressions. */
#include "libmbd/compile/compiler.h"

#include <stdarg.h>
#include <stdint.h>
#include <stdio.h>
#include <string.h>

#include "libmbd/util/alloc.h"

int cmp_loc_err(compiler *c, int code, const mbd_loc *loc, const char *fmt, ...)
{
  char msg[MBD_ERR_MSG_SIZE];
  va_list ap;
  va_start(ap, fmt);
  vsnprintf(msg, sizeof msg, fmt, ap);
  va_end(ap);
  if (loc && loc->file)
    return mbd_err_set(c->err, code, "%s:%d: element %s: %s", loc->file, loc->line,
                       loc->element ? loc->element : "?", msg);
  return mbd_err_set(c->err, code, "%s: %s", c->spec->file ? c->spec->file : "model", msg);
}

int cmp_graph_status(compiler *c)
{
  mbd_err e;
  int rc = mbd_sym_status(c->g, &e);
  if (rc != MBD_OK) mbd_err_set(c->err, rc, "expression graph: %s", e.msg);
  return rc;
}

/* The names are also indexed by an open-addressing hash table (name_tab,
 * name_cap slots, a power of two at least twice the entries; -1 empty), so a
 * lookup costs O(1) whatever the number of parameters and coordinates.  The
 * first entry of a name wins, as in a search of the list in order. */
static size_t name_hash(const char *s)
{
  uint64_t h = 1469598103934665603ULL;   /* FNV-1a */
  for (; *s; s++) h = (h ^ (unsigned char)*s) * 1099511628211ULL;
  return (size_t)(h ^ (h >> 29));
}

/* The first index i (in order) whose name equals that of an earlier
 * element, in an array of n structs of `stride` bytes with the name (a
 * char *) at `offset`: -1 if the names are distinct, -2 when out of memory.
 * A hash table, so a model of thousands of bodies, contacts or fails is
 * checked in linear time (the pairwise check was quadratic). */
long cmp_first_duplicate(const void *base, size_t n, size_t stride, size_t offset)
{
  size_t cap = 16, i;
  long res = -1;
  int *tab;
#define NAME_AT(i) (*(char *const *)((const char *)base + (i) * stride + offset))
  while (cap < 2 * n) cap *= 2;
  if (!(tab = mbd_malloc(cap * sizeof *tab))) return -2;
  memset(tab, 0xff, cap * sizeof *tab);
  for (i = 0; i < n && res < 0; i++) {
    const char *name = NAME_AT(i);
    size_t h;
    if (!name) continue;
    for (h = name_hash(name) & (cap - 1); tab[h] >= 0; h = (h + 1) & (cap - 1))
      if (strcmp(NAME_AT((size_t)tab[h]), name) == 0) break;
    if (tab[h] >= 0) res = (long)i;
    else tab[h] = (int)i;
  }
#undef NAME_AT
  mbd_free(tab);
  return res;
}

const name_entry *cmp_find_name(const compiler *c, const char *name)
{
  if (!c->name_cap) return NULL;
  for (size_t i = name_hash(name) & (c->name_cap - 1); c->name_tab[i] >= 0;
       i = (i + 1) & (c->name_cap - 1))
    if (strcmp(c->names[c->name_tab[i]].name, name) == 0) return &c->names[c->name_tab[i]];
  return NULL;
}

/* Append an entry (the caller has room in c->names) and index it unless the
 * name is already there; a NULL name is skipped. */
static void name_insert(compiler *c, const char *name, int kind, int index)
{
  size_t i;
  if (!name) return;   /* a variable the graph could not make: cmp_graph_status reports it */
  i = name_hash(name) & (c->name_cap - 1);
  c->names[c->n_names].name = name;
  c->names[c->n_names].kind = kind;
  c->names[c->n_names].index = index;
  for (; c->name_tab[i] >= 0; i = (i + 1) & (c->name_cap - 1))
    if (strcmp(c->names[c->name_tab[i]].name, name) == 0) break;
  if (c->name_tab[i] < 0) c->name_tab[i] = (int)c->n_names;
  c->n_names++;
}

int cmp_add_name(compiler *c, const char *name, int kind, int index, const mbd_loc *loc)
{
  const char *what = mbd_sym_reserved(name);
  if (!name || !*name) return cmp_loc_err(c, MBD_ESCHEMA, loc, "empty name");
  if (strlen(name) > MBD_SYM_MAX_NAME)
    return cmp_loc_err(c, MBD_ELIMIT, loc, "name of %zu bytes (limit %d): '%.32s...'", strlen(name),
                   MBD_SYM_MAX_NAME, name);
  if (what)
    return cmp_loc_err(c, MBD_ENAME, loc, "the name '%s' is reserved: it is %s of the expression "
                   "language (choose another name)", name, what);
  if (cmp_find_name(c, name))
    return cmp_loc_err(c, MBD_ENAME, loc, "duplicate name '%s'", name);
  name_insert(c, name, kind, index);
  return MBD_OK;
}

/* Parser callback: parameters, and (where allowed) coordinates and rates. */
static int resolve(void *ctx, mbd_sym *g, const char *name, mbd_node *out)
{
  compiler *c = ctx;
  const name_entry *e = cmp_find_name(c, name);
  (void)g;
  if (!e) return 1;
  switch (e->kind) {
  case NAME_PARAM:
    if (!c->param_expr) return 1;
    *out = c->param_expr[e->index];
    return *out == MBD_NODE_ERR;
  case NAME_COORD:
    if (!c->allow_state) return 1;
    *out = c->q[e->index];
    return 0;
  case NAME_RATE:
    if (!c->allow_state) return 1;
    *out = c->qd[e->index];
    return 0;
  }
  return 1;
}

/* Parse the expression text of attribute `attr` of the element at `loc`. */
int cmp_parse(compiler *c, const char *text, const mbd_loc *loc, const char *attr,
                 mbd_node *out)
{
  mbd_err e;
  int col = 0;
  if (!text) return cmp_loc_err(c, MBD_ESCHEMA, loc, "missing attribute %s", attr);
  *out = mbd_sym_parse(c->g, text, resolve, c, &col, &e);
  if (*out == MBD_NODE_ERR) {
    if (e.code == MBD_ENAME && !c->allow_state)
      return cmp_loc_err(c, e.code, loc, "attribute %s=\"%s\": %s (only parameters may appear here)",
                     attr, text, e.msg);
    return cmp_loc_err(c, e.code, loc, "attribute %s=\"%s\": %s", attr, text, e.msg);
  }
  return MBD_OK;
}

/* Evaluate expressions at the default parameters (for checks; every other
 * variable is 0).  The variable values are kept in c->defvals and extended
 * (not rebuilt) when the graph has gained variables, so a check costs the
 * expression's cone, not the number of variables. */
int cmp_eval_many(compiler *c, size_t n, const mbd_node *roots, double *out)
{
  int nv = mbd_sym_var_count(c->g), rc;
  if (nv > c->n_defvals) {
    double *v = mbd_realloc(c->defvals, ((size_t)nv + 1) * sizeof *v);
    if (!v) return mbd_err_set(c->err, MBD_ENOMEM, "out of memory");
    memset(v + c->n_defvals, 0, (size_t)(nv - c->n_defvals) * sizeof *v);
    c->defvals = v;
    c->n_defvals = nv;
    for (int i = 0; i < c->m->np; i++) {
      int vi = mbd_sym_var_index(c->g, c->pvar[i]);
      if (vi >= 0) v[vi] = c->m->p_default[i];
    }
  }
  rc = mbd_sym_eval(c->g, n, roots, c->defvals, out);
  if (rc != MBD_OK) return mbd_err_set(c->err, rc, "out of memory");
  return MBD_OK;
}

int cmp_eval_default(compiler *c, mbd_node n, double *v) { return cmp_eval_many(c, 1, &n, v); }

/* The generalised coordinates: one per joint, named by the joint, with
 * their VAR nodes q and qd; the rate names "q'" share the coordinate's
 * entry with kind RATE.  After the parameters (a parameter named "q'" is an
 * error here). */
int cmp_compile_coords(compiler *c)
{
  const mbd_spec *s = c->spec;
  mbd_model *m = c->m;
  int nq = m->nq, rc;
  char buf[MBD_SYM_MAX_NAME + 8];
  int iq = 0;
  for (size_t b = 0; b < s->n_bodies; b++)
    for (size_t k = 0; k < s->bodies[b].n_joints; k++, iq++) {
      const mbd_spec_joint *sj = &s->bodies[b].joints[k];
      size_t len = sj->name ? strlen(sj->name) : 0;
      if (len == 0 || len > MBD_SYM_MAX_NAME)
        return cmp_loc_err(c, MBD_ESCHEMA, &sj->loc, "joint name missing or too long");
      if (strchr(sj->name, '\''))
        return cmp_loc_err(c, MBD_ESCHEMA, &sj->loc, "joint name '%s' may not contain a prime", sj->name);
      if ((rc = cmp_add_name(c, sj->name, NAME_COORD, iq, &sj->loc))) return rc;
      snprintf(buf, sizeof buf, "%s'", sj->name);
      m->q_names[iq] = mbd_strdup(sj->name);
      if (!m->q_names[iq]) return mbd_err_set(c->err, MBD_ENOMEM, "out of memory");
      c->q[iq] = mbd_sym_var(c->g, sj->name);
      c->qd[iq] = mbd_sym_var(c->g, buf);
    }
  /* rate names "q'" share the coordinate's entry with kind RATE */
  for (int i = 0; i < nq; i++) {
    const char *rn = mbd_sym_var_name(c->g, mbd_sym_var_index(c->g, c->qd[i]));
    const name_entry *dup = rn ? cmp_find_name(c, rn) : NULL;
    if (dup && dup->kind == NAME_PARAM)   /* a parameter named "q'" would shadow the rate */
      return cmp_loc_err(c, MBD_ENAME, &s->params[dup->index].loc,
                         "duplicate name '%s' (the rate of coordinate '%s')", rn, m->q_names[i]);
    name_insert(c, rn, NAME_RATE, i);
  }
  return MBD_OK;
}
