/* libmbd/compile/kinematics.c — body frames along the joint chain (one
 * table entry per joint type), the mass coordinates x_k(q) with their masses,
 * and the drawing's mass points. */
#include "libmbd/compile/compiler.h"

#include <math.h>
#include <string.h>

#include "libmbd/util/alloc.h"

/* ----------------------------------------------------------- kinematics */

static int push_x(compiler *c, mbd_node x, mbd_node m, int kind, int body)
{
  if (c->nx == c->cap_x) {
    size_t cap = c->cap_x ? 2 * c->cap_x : 16;
    mbd_node *nx = mbd_realloc(c->x, cap * sizeof *nx);
    if (!nx) return mbd_err_set(c->err, MBD_ENOMEM, "out of memory");
    c->x = nx;
    mbd_node *nm = mbd_realloc(c->mx, cap * sizeof *nm);
    if (!nm) return mbd_err_set(c->err, MBD_ENOMEM, "out of memory");
    c->mx = nm;
    int *nk = mbd_realloc(c->x_kind, cap * sizeof *nk);
    if (!nk) return mbd_err_set(c->err, MBD_ENOMEM, "out of memory");
    c->x_kind = nk;
    int *nb = mbd_realloc(c->x_body, cap * sizeof *nb);
    if (!nb) return mbd_err_set(c->err, MBD_ENOMEM, "out of memory");
    c->x_body = nb;
    c->cap_x = cap;
  }
  c->x[c->nx] = x;
  c->mx[c->nx] = m;
  c->x_kind[c->nx] = kind;
  c->x_body[c->nx] = body;
  c->nx++;
  return MBD_OK;
}

static int push_draw_mass(compiler *c, mbd_node x, mbd_node y, int body, double mass)
{
  if (c->ndm == c->cap_dm) {
    size_t cap = c->cap_dm ? 2 * c->cap_dm : 8;
    mbd_node *n = mbd_realloc(c->dm, 2 * cap * sizeof *n);
    if (!n) return mbd_err_set(c->err, MBD_ENOMEM, "out of memory");
    c->dm = n;
    int *b = mbd_realloc(c->dm_body, cap * sizeof *b);
    if (!b) return mbd_err_set(c->err, MBD_ENOMEM, "out of memory");
    c->dm_body = b;
    double *v = mbd_realloc(c->dm_mass, cap * sizeof *v);
    if (!v) return mbd_err_set(c->err, MBD_ENOMEM, "out of memory");
    c->dm_mass = v;
    c->cap_dm = cap;
  }
  c->dm[2 * c->ndm] = x;
  c->dm[2 * c->ndm + 1] = y;
  c->dm_body[c->ndm] = body;
  c->dm_mass[c->ndm] = mass;
  c->ndm++;
  return MBD_OK;
}

/* (ox, oy) + R(th) (vx, vy) */
void cmp_frame_point(mbd_sym *g, mbd_node ox, mbd_node oy, mbd_node th, mbd_node vx,
                        mbd_node vy, mbd_node *px, mbd_node *py)
{
  mbd_node ct = mbd_sym_unary(g, MBD_OP_COS, th), st = mbd_sym_unary(g, MBD_OP_SIN, th);
  *px = mbd_sym_add(g, ox, mbd_sym_sub(g, mbd_sym_mul(g, ct, vx), mbd_sym_mul(g, st, vy)));
  *py = mbd_sym_add(g, oy, mbd_sym_add(g, mbd_sym_mul(g, st, vx), mbd_sym_mul(g, ct, vy)));
}

int cmp_parse_vec(compiler *c, char *const v[2], const mbd_loc *loc, const char *attr,
                     double dx, double dy, mbd_node *x, mbd_node *y)
{
  int rc;
  if (!v[0] && !v[1]) {
    *x = mbd_sym_const(c->g, dx);
    *y = mbd_sym_const(c->g, dy);
    return cmp_graph_status(c);
  }
  if ((rc = cmp_parse(c, v[0], loc, attr, x))) return rc;
  return cmp_parse(c, v[1], loc, attr, y);
}

int cmp_find_body(const mbd_spec *s, const char *name)
{
  if (!name) return -1;
  for (size_t i = 0; i < s->n_bodies; i++)
    if (strcmp(s->bodies[i].name, name) == 0) return (int)i;
  return -1;
}

/* ------------------------------------------------------- joint types */

/* A hinge turns the frame by its coordinate. */
static int hinge_chain(compiler *c, const mbd_spec_joint *sj, mbd_node qv, mbd_node *ox, mbd_node *oy,
                       mbd_node *th)
{
  (void)sj;
  (void)ox;
  (void)oy;
  *th = mbd_sym_add(c->g, *th, qv);
  return MBD_OK;
}

/* A slide moves the frame's origin by its coordinate along its axis. */
static int slide_chain(compiler *c, const mbd_spec_joint *sj, mbd_node qv, mbd_node *ox, mbd_node *oy,
                       mbd_node *th)
{
  mbd_sym *g = c->g;
  mbd_node ax, ay;
  double vx, vy;
  int rc;
  if ((rc = cmp_parse_vec(c, sj->axis, &sj->loc, "axis", 1.0, 0.0, &ax, &ay))) return rc;
  if ((rc = cmp_eval_default(c, ax, &vx)) || (rc = cmp_eval_default(c, ay, &vy))) return rc;
  if (!(isfinite(vx) && isfinite(vy)) || hypot(vx, vy) < 1e-12)
    return cmp_loc_err(c, MBD_EMODEL, &sj->loc, "slide joint '%s' has a zero or non-finite axis",
                       sj->name);
  /* unit direction, in the frame of the body before this joint */
  mbd_node len = mbd_sym_unary(g, MBD_OP_SQRT,
                               mbd_sym_add(g, mbd_sym_mul(g, ax, ax), mbd_sym_mul(g, ay, ay)));
  ax = mbd_sym_div(g, ax, len);
  ay = mbd_sym_div(g, ay, len);
  mbd_node zx = mbd_sym_const(g, 0.0);
  mbd_node dx, dy;
  cmp_frame_point(g, zx, zx, *th, mbd_sym_mul(g, ax, qv), mbd_sym_mul(g, ay, qv), &dx, &dy);
  *ox = mbd_sym_add(g, *ox, dx);
  *oy = mbd_sym_add(g, *oy, dy);
  return MBD_OK;
}

/* One entry per joint type, indexed by mbd_joint_type: a new joint type is
 * its chain function and its entry here. */
static const cmp_joint_kind joint_kinds[] = {
  [MBD_JOINT_HINGE] = {"hinge", 1, hinge_chain},
  [MBD_JOINT_SLIDE] = {"slide", 0, slide_chain},
};

const cmp_joint_kind *cmp_joint_kind_of(mbd_joint_type type)
{
  if ((unsigned)type >= sizeof joint_kinds / sizeof joint_kinds[0] || !joint_kinds[type].chain) return NULL;
  return &joint_kinds[type];
}

/* ---------------------------------------------------- body frames, masses */

int cmp_compile_bodies(compiler *c)
{
  const mbd_spec *s = c->spec;
  mbd_model *m = c->m;
  mbd_sym *g = c->g;
  int rc, iq = 0;

  m->nbody = (int)s->n_bodies;
  m->bodies = mbd_calloc(s->n_bodies + 1, sizeof *m->bodies);
  c->ox = mbd_calloc(s->n_bodies + 1, sizeof *c->ox);
  c->oy = mbd_calloc(s->n_bodies + 1, sizeof *c->oy);
  c->th = mbd_calloc(s->n_bodies + 1, sizeof *c->th);
  if (!m->bodies || !c->ox || !c->oy || !c->th)
    return mbd_err_set(c->err, MBD_ENOMEM, "out of memory");
  long dup = cmp_first_duplicate(s->bodies, s->n_bodies, sizeof *s->bodies, offsetof(mbd_spec_body, name));
  if (dup == -2) return mbd_err_set(c->err, MBD_ENOMEM, "out of memory");

  for (size_t b = 0; b < s->n_bodies; b++) {
    const mbd_spec_body *sb = &s->bodies[b];
    if ((long)b == dup)
      return cmp_loc_err(c, MBD_ENAME, &sb->loc, "duplicate body name '%s'", sb->name);
    m->bodies[b].name = mbd_strdup(sb->name);
    if (!m->bodies[b].name) return mbd_err_set(c->err, MBD_ENOMEM, "out of memory");
    m->bodies[b].parent = sb->parent;
    mbd_node ox, oy, th, px, py;
    if (sb->parent < 0) {
      ox = mbd_sym_const(g, 0.0);
      oy = ox;
      th = ox;
    } else {
      ox = c->ox[sb->parent];
      oy = c->oy[sb->parent];
      th = c->th[sb->parent];
    }
    if ((rc = cmp_parse_vec(c, sb->pos, &sb->loc, "pos", 0.0, 0.0, &px, &py))) return rc;
    cmp_frame_point(g, ox, oy, th, px, py, &ox, &oy);
    for (size_t k = 0; k < sb->n_joints; k++) {
      const mbd_spec_joint *sj = &sb->joints[k];
      const cmp_joint_kind *jk = cmp_joint_kind_of(sj->type);
      if (!jk) return cmp_loc_err(c, MBD_ESCHEMA, &sj->loc, "joint '%s' of unknown type %d", sj->name, (int)sj->type);
      if ((rc = jk->chain(c, sj, c->q[iq++], &ox, &oy, &th))) return rc;
    }
    c->ox[b] = ox;
    c->oy[b] = oy;
    c->th[b] = th;
    /* mass elements */
    int n_inertial = 0;
    for (size_t k = 0; k < sb->n_masses; k++) {
      const mbd_spec_mass *sm = &sb->masses[k];
      mbd_node mass, inertia = MBD_NODE_ERR, cx, cy, x, y;
      double vm, vi = 0.0;
      if ((rc = cmp_parse(c, sm->mass, &sm->loc, "mass", &mass))) return rc;
      if ((rc = cmp_eval_default(c, mass, &vm))) return rc;
      if (!isfinite(vm) || vm < 0.0)
        return cmp_loc_err(c, MBD_EMODEL, &sm->loc, "mass %s = %g must be finite and >= 0",
                       sm->mass, vm);
      if (sm->inertia) {
        n_inertial++;
        if ((rc = cmp_parse(c, sm->inertia, &sm->loc, "inertia", &inertia))) return rc;
        if ((rc = cmp_eval_default(c, inertia, &vi))) return rc;
        if (!isfinite(vi) || vi < 0.0)
          return cmp_loc_err(c, MBD_EMODEL, &sm->loc, "inertia %s = %g must be finite and >= 0",
                         sm->inertia, vi);
      }
      if ((rc = cmp_parse_vec(c, sm->pos, &sm->loc, sm->inertia ? "com" : "pos", 0.0, 0.0, &cx, &cy)))
        return rc;
      cmp_frame_point(g, ox, oy, th, cx, cy, &x, &y);
      if ((rc = push_x(c, x, mass, 0, (int)b)) || (rc = push_x(c, y, mass, 1, (int)b))) return rc;
      if ((rc = push_draw_mass(c, x, y, (int)b, vm))) return rc;
      if (sm->inertia && (rc = push_x(c, th, inertia, 2, (int)b))) return rc;
    }
    m->bodies[b].has_inertia = n_inertial > 0;
    m->bodies[b].n_masses = (int)sb->n_masses;
  }
  return cmp_graph_status(c);
}
