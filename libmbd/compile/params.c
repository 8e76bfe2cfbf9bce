/* libmbd/compile/params.c — parameters: the values parsed, the uses of
 * each, a topological order (a cycle is an error naming it), and each
 * derived parameter expanded in the leaf parameters. */
#include "libmbd/compile/compiler.h"

#include <math.h>
#include <stdio.h>
#include <string.h>

#include "libmbd/util/alloc.h"

/* ----------------------------------------------------------- parameters */

/* The parameters a raw (parsed) value uses, as a CSR list: the uses of
 * parameter i are dep[ptr[i] .. ptr[i+1]-1], ascending, each once.  While
 * the values are parsed every parameter is its own VAR, so the cone of raw[i]
 * is the parsed text's expression and the walk costs its size; `stamp` (one
 * int per graph node) marks the nodes seen for the current i. */
static int param_uses(compiler *c, size_t np, const mbd_node *raw, const int *var_param,
                      int **ptr_out, int **dep_out)
{
  mbd_sym *g = c->g;
  size_t nn = mbd_sym_node_count(g), cap = 2 * np + 16, n = 0;
  int *stamp = mbd_calloc(nn + 1, sizeof *stamp);
  int *ptr = mbd_calloc(np + 1, sizeof *ptr);
  int *dep = mbd_malloc(cap * sizeof *dep);
  mbd_node *st = mbd_malloc((nn + 1) * sizeof *st);
  int nv = mbd_sym_var_count(g);
  if (!stamp || !ptr || !dep || !st) goto nomem;
  for (size_t i = 0; i < np; i++) {
    size_t top = 0, first = n;
    ptr[i] = (int)n;
    st[top++] = raw[i];
    stamp[raw[i]] = (int)i + 1;
    while (top > 0) {
      mbd_node x = st[--top];
      mbd_sym_op op = mbd_sym_node_op(g, x);
      if (op == MBD_OP_VAR) {
        int vi = mbd_sym_var_index(g, x), p = vi >= 0 && vi < nv ? var_param[vi] : -1;
        if (p < 0) continue;
        if (n == cap) {
          int *nd = mbd_realloc(dep, 2 * cap * sizeof *nd);
          if (!nd) goto nomem;
          dep = nd;
          cap *= 2;
        }
        dep[n++] = p;
        continue;
      }
      for (int a = 0; a < mbd_sym_op_arity(op); a++) {
        mbd_node y = mbd_sym_node_arg(g, x, a);
        if (y >= 0 && stamp[y] != (int)i + 1) {
          stamp[y] = (int)i + 1;
          st[top++] = y;
        }
      }
    }
    /* ascending (insertion sort: a value uses few parameters) */
    for (size_t a = first + 1; a < n; a++)
      for (size_t b = a; b > first && dep[b - 1] > dep[b]; b--) {
        int t = dep[b];
        dep[b] = dep[b - 1];
        dep[b - 1] = t;
      }
  }
  ptr[np] = (int)n;
  mbd_free(stamp);
  mbd_free(st);
  *ptr_out = ptr;
  *dep_out = dep;
  return MBD_OK;
nomem:
  mbd_free(stamp);
  mbd_free(st);
  mbd_free(ptr);
  mbd_free(dep);
  return mbd_err_set(c->err, MBD_ENOMEM, "out of memory");
}

/* Topological order of the parameters (Kahn, with in-degrees and the
 * reversed edges): order[0 .. *norder-1]; a parameter is ready when every
 * parameter it uses is ordered (first those that use none, in index order,
 * then each as it becomes ready).  What stays unordered lies on a cycle or
 * uses one (state[i] == 0): the same set for any topological search, so the
 * same parameter is blamed as before.  Linear in parameters + uses. */
static int param_order(compiler *c, size_t np, const int *ptr, const int *dep, int *state,
                       int *order, size_t *norder)
{
  int *indeg = mbd_calloc(np + 1, sizeof *indeg);
  int *rptr = mbd_calloc(np + 2, sizeof *rptr);
  int *rdep = mbd_malloc(((size_t)ptr[np] + 1) * sizeof *rdep);
  size_t head = 0, tail = 0;
  if (!indeg || !rptr || !rdep) {
    mbd_free(indeg);
    mbd_free(rptr);
    mbd_free(rdep);
    return mbd_err_set(c->err, MBD_ENOMEM, "out of memory");
  }
  for (size_t i = 0; i < np; i++) {
    indeg[i] = ptr[i + 1] - ptr[i];
    for (int k = ptr[i]; k < ptr[i + 1]; k++) rptr[dep[k] + 1]++;
  }
  for (size_t i = 0; i < np; i++) rptr[i + 1] += rptr[i];
  for (size_t i = 0; i < np; i++)   /* users of each parameter, ascending */
    for (int k = ptr[i]; k < ptr[i + 1]; k++) rdep[rptr[dep[k]]++] = (int)i;
  for (size_t i = np; i > 0; i--) rptr[i] = rptr[i - 1];
  rptr[0] = 0;
  for (size_t i = 0; i < np; i++)
    if (indeg[i] == 0) order[tail++] = (int)i;
  while (head < tail) {
    int i = order[head++];
    state[i] = 1;
    for (int k = rptr[i]; k < rptr[i + 1]; k++)
      if (--indeg[rdep[k]] == 0) order[tail++] = rdep[k];
  }
  *norder = tail;
  mbd_free(indeg);
  mbd_free(rptr);
  mbd_free(rdep);
  return MBD_OK;
}

/* Expand the derived parameters in topological order: each raw value with
 * the derived parameters it uses replaced at once by their expansions (in
 * leaf parameters), so the work is the size of the raw value, not of the
 * expansions; then their values at the defaults, all in one evaluation. */
static int param_expand(compiler *c, const mbd_node *raw, const mbd_node *var, const int *ptr,
                        const int *dep, const int *order, size_t norder)
{
  const mbd_spec *s = c->spec;
  size_t np = s->n_params, nd = 0, maxu = 0;
  mbd_node *from, *to, *roots;
  double *vals;
  int rc = MBD_OK;
  for (size_t i = 0; i < np; i++)
    if ((size_t)(ptr[i + 1] - ptr[i]) > maxu) maxu = (size_t)(ptr[i + 1] - ptr[i]);
  from = mbd_malloc((maxu + 1) * sizeof *from);
  to = mbd_malloc((maxu + 1) * sizeof *to);
  roots = mbd_malloc((np + 1) * sizeof *roots);
  vals = mbd_malloc((np + 1) * sizeof *vals);
  if (!from || !to || !roots || !vals) {
    rc = mbd_err_set(c->err, MBD_ENOMEM, "out of memory");
    goto done;
  }
  for (size_t oi = 0; oi < norder; oi++) {
    int i = order[oi];
    size_t n = 0;
    if (c->param_leaf[i] >= 0) continue;
    for (int k = ptr[i]; k < ptr[i + 1]; k++)
      if (c->param_leaf[dep[k]] < 0 && dep[k] != i) {
        from[n] = var[dep[k]];
        to[n++] = c->param_expr[dep[k]];
      }
    c->param_expr[i] = n ? mbd_sym_subst(c->g, raw[i], n, from, to) : raw[i];
    if ((rc = cmp_graph_status(c))) goto done;
  }
  for (size_t i = 0; i < np; i++)
    if (c->param_leaf[i] < 0) roots[nd++] = c->param_expr[i];
  if (nd > 0 && (rc = cmp_eval_many(c, nd, roots, vals))) goto done;
  nd = 0;
  for (size_t i = 0; i < np; i++) {
    if (c->param_leaf[i] >= 0) continue;
    c->param_value[i] = vals[nd++];
    if (!isfinite(c->param_value[i])) {
      rc = cmp_loc_err(c, MBD_EMODEL, &s->params[i].loc,
                   "parameter '%s' = %s is not finite at the default values",
                   s->params[i].name, s->params[i].value);
      goto done;
    }
  }
done:
  mbd_free(from);
  mbd_free(to);
  mbd_free(roots);
  mbd_free(vals);
  return rc;
}

int cmp_compile_params(compiler *c)
{
  const mbd_spec *s = c->spec;
  size_t np = s->n_params;
  mbd_node *raw = NULL, *var = NULL;
  int *state = NULL, *order = NULL, *var_param = NULL, *uptr = NULL, *udep = NULL;
  int rc = MBD_OK;
  size_t norder = 0;

  c->n_all_params = np;
  c->param_expr = mbd_calloc(np + 1, sizeof *c->param_expr);
  c->param_value = mbd_calloc(np + 1, sizeof *c->param_value);
  c->param_leaf = mbd_calloc(np + 1, sizeof *c->param_leaf);
  raw = mbd_calloc(np + 1, sizeof *raw);
  var = mbd_calloc(np + 1, sizeof *var);
  state = mbd_calloc(np + 1, sizeof *state);
  order = mbd_calloc(np + 1, sizeof *order);
  if (!c->param_expr || !c->param_value || !c->param_leaf || !raw || !var || !state || !order) {
    rc = mbd_err_set(c->err, MBD_ENOMEM, "out of memory");
    goto done;
  }
  for (size_t i = 0; i < np; i++) {
    rc = cmp_add_name(c, s->params[i].name, NAME_PARAM, (int)i, &s->params[i].loc);
    if (rc) goto done;
    var[i] = mbd_sym_var(c->g, s->params[i].name);
    c->param_expr[i] = var[i];      /* while parsing: each name is its own VAR */
  }
  if ((rc = cmp_graph_status(c))) goto done;
  for (size_t i = 0; i < np; i++) {
    rc = cmp_parse(c, s->params[i].value, &s->params[i].loc, "value", &raw[i]);
    if (rc) goto done;
  }
  /* which parameters each value uses, then a topological order */
  var_param = mbd_malloc(((size_t)mbd_sym_var_count(c->g) + 1) * sizeof *var_param);
  if (!var_param) {
    rc = mbd_err_set(c->err, MBD_ENOMEM, "out of memory");
    goto done;
  }
  for (int v = 0; v < mbd_sym_var_count(c->g); v++) var_param[v] = -1;
  for (size_t i = 0; i < np; i++) var_param[mbd_sym_var_index(c->g, var[i])] = (int)i;
  if ((rc = param_uses(c, np, raw, var_param, &uptr, &udep))) goto done;
  if ((rc = param_order(c, np, uptr, udep, state, order, &norder))) goto done;
  if (norder < np) {
    /* What is unordered uses itself or depends on a cycle (l = c*4 with
     * c = r, r = c): blame a parameter on the cycle.  Walk from the first
     * unordered one to an unordered parameter it uses (there is one, or it
     * would be ready) until a parameter repeats; it lies on the cycle. */
    size_t i = 0, k;
    while (state[i]) i++;
    for (k = 0; k < np; k++) order[k] = -1;   /* reused: the successor on the walk */
    while (order[i] < 0) {
      int k2 = uptr[i];
      while (k2 < uptr[i + 1] && state[udep[k2]]) k2++;
      if (k2 == uptr[i + 1]) break;   /* not expected */
      order[i] = udep[k2];
      i = (size_t)udep[k2];
    }
    /* the cycle, from i back to i, for the message */
    char path[MBD_ERR_MSG_SIZE / 2];
    size_t len = (size_t)snprintf(path, sizeof path, "%s", s->params[i].name), start = i;
    for (k = 0; k < np && order[i] >= 0 && len < sizeof path; k++) {
      i = (size_t)order[i];
      len += (size_t)snprintf(path + len, sizeof path - len, " -> %s", s->params[i].name);
      if (i == start) break;
    }
    rc = cmp_loc_err(c, MBD_ENAME, &s->params[start].loc,
                 "parameter '%s' is defined in terms of itself (circular definition: %s)",
                 s->params[start].name, path);
    goto done;
  }
  /* Leaves: values that fold to a constant.  Derived: expanded in leaves. */
  int np_leaf = 0;
  for (size_t i = 0; i < np; i++) {
    double v;
    c->param_leaf[i] = -1;
    if (mbd_sym_is_const(c->g, raw[i], &v)) c->param_leaf[i] = np_leaf++;
  }
  c->m->np = np_leaf;
  c->m->p_names = mbd_calloc((size_t)np_leaf + 1, sizeof(char *));
  c->m->p_units = mbd_calloc((size_t)np_leaf + 1, sizeof(char *));
  c->m->p_desc = mbd_calloc((size_t)np_leaf + 1, sizeof(char *));
  c->m->p_default = mbd_calloc((size_t)np_leaf + 1, sizeof(double));
  c->pvar = mbd_calloc((size_t)np_leaf + 1, sizeof(mbd_node));
  if (!c->m->p_names || !c->m->p_units || !c->m->p_desc || !c->m->p_default || !c->pvar) {
    rc = mbd_err_set(c->err, MBD_ENOMEM, "out of memory");
    goto done;
  }
  for (size_t i = 0; i < np; i++) {
    int k = c->param_leaf[i];
    if (k < 0) continue;
    double v = 0.0;
    mbd_sym_is_const(c->g, raw[i], &v);
    if (!isfinite(v)) {
      rc = cmp_loc_err(c, MBD_EMODEL, &s->params[i].loc, "parameter '%s' is not finite",
                   s->params[i].name);
      goto done;
    }
    c->m->p_default[k] = v;
    c->m->p_names[k] = mbd_strdup(s->params[i].name);
    c->m->p_units[k] = mbd_strdup(s->params[i].unit);
    c->m->p_desc[k] = mbd_strdup(s->params[i].desc);
    if (!c->m->p_names[k] || (s->params[i].unit && !c->m->p_units[k]) ||
        (s->params[i].desc && !c->m->p_desc[k])) {
      rc = mbd_err_set(c->err, MBD_ENOMEM, "out of memory");
      goto done;
    }
    c->pvar[k] = var[i];
    c->param_expr[i] = var[i];
    c->param_value[i] = v;
  }
  rc = param_expand(c, raw, var, uptr, udep, order, norder);
done:
  mbd_free(raw);
  mbd_free(var);
  mbd_free(state);
  mbd_free(order);
  mbd_free(var_param);
  mbd_free(uptr);
  mbd_free(udep);
  return rc;
}

