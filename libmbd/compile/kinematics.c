/* libmbd/compile/kinematics.c — body frames along the joint chain (one
 * table entry per joint type), the mass coordinates x_k(q) with their masses,
 * and the drawing's mass points.  In a spatial model a frame stays the
 * planar angle th while its hinges turn about +-z and becomes a rotation
 * matrix (symbolic Rodrigues) at the first other axis; the body-frame
 * angular velocity is built beside it, and inertia tensors are checked. */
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
    int *nk2 = mbd_realloc(c->x_blk, cap * sizeof *nk2);
    if (!nk2) return mbd_err_set(c->err, MBD_ENOMEM, "out of memory");
    c->x_blk = nk2;
    mbd_node *nw = mbd_realloc(c->x_iw, 3 * cap * sizeof *nw);
    if (!nw) return mbd_err_set(c->err, MBD_ENOMEM, "out of memory");
    c->x_iw = nw;
    mbd_node *nf = mbd_realloc(c->x_wf, 3 * cap * sizeof *nf);
    if (!nf) return mbd_err_set(c->err, MBD_ENOMEM, "out of memory");
    c->x_wf = nf;
    c->cap_x = cap;
  }
  c->x[c->nx] = x;
  c->mx[c->nx] = m;
  c->x_kind[c->nx] = kind;
  c->x_body[c->nx] = body;
  c->x_blk[c->nx] = -1;
  c->nx++;
  return MBD_OK;
}

/* The three rows of a body's angular velocity w (kind 4), coupled through
 * the inertia tensor I (3 x 3, row-major); wf the angular velocity of the
 * frame w and I are taken in (NULL: the body frame, which turns at w). */
static int push_w(compiler *c, const mbd_node *w, const mbd_node *wf, const mbd_node *I, int body)
{
  int rc;
  size_t k0 = c->nx;
  for (int r = 0; r < 3; r++)
    if ((rc = push_x(c, w[r], I[4 * r], 4, body))) return rc;
  for (int r = 0; r < 3; r++) {
    c->x_blk[k0 + r] = (int)k0;
    for (int q = 0; q < 3; q++) {
      c->x_iw[3 * (k0 + r) + q] = I[3 * r + q];
      c->x_wf[3 * (k0 + r) + q] = wf ? wf[q] : MBD_NODE_ERR;
    }
  }
  return MBD_OK;
}

static int push_draw_mass(compiler *c, const mbd_node *x, int body, double mass)
{
  if (c->ndm == c->cap_dm) {
    size_t cap = c->cap_dm ? 2 * c->cap_dm : 8;
    mbd_node *n = mbd_realloc(c->dm, 3 * cap * sizeof *n);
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
  c->dm[3 * c->ndm] = x[0];
  c->dm[3 * c->ndm + 1] = x[1];
  c->dm[3 * c->ndm + 2] = c->dim == 3 ? x[2] : MBD_NODE_ERR;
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

int cmp_parse_vec3(compiler *c, char *const v[3], const mbd_loc *loc, const char *attr,
                   const double d[3], mbd_node *out)
{
  int rc;
  for (int i = 0; i < 3; i++) {
    if (!v[0] && !v[1] && !v[2]) out[i] = mbd_sym_const(c->g, d[i]);
    else if (!v[i]) out[i] = mbd_sym_const(c->g, 0.0);
    else if ((rc = cmp_parse(c, v[i], loc, attr, &out[i]))) return rc;
  }
  return cmp_graph_status(c);
}

/* A vector attribute with the model's number of components (out[2] = 0 in
 * a planar model). */
static int parse_vec_dim(compiler *c, char *const v[3], const mbd_loc *loc, const char *attr,
                         const double d[3], mbd_node *out)
{
  if (c->dim == 3) return cmp_parse_vec3(c, v, loc, attr, d, out);
  out[2] = mbd_sym_const(c->g, 0.0);
  return cmp_parse_vec(c, v, loc, attr, d[0], d[1], &out[0], &out[1]);
}

/* R v (R row-major 3 x 3) */
static void mat_vec(mbd_sym *g, const mbd_node *R, const mbd_node *v, mbd_node *out)
{
  for (int i = 0; i < 3; i++)
    out[i] = mbd_sym_add(g, mbd_sym_add(g, mbd_sym_mul(g, R[3 * i], v[0]), mbd_sym_mul(g, R[3 * i + 1], v[1])),
                         mbd_sym_mul(g, R[3 * i + 2], v[2]));
}

void cmp_frame_apply(compiler *c, const cmp_frame *f, const mbd_node *v, mbd_node *out)
{
  mbd_sym *g = c->g;
  if (f->planar) {
    cmp_frame_point(g, f->o[0], f->o[1], f->th, v[0], v[1], &out[0], &out[1]);
    if (c->dim == 3) out[2] = mbd_sym_add(g, f->o[2], v[2]);
    return;
  }
  mbd_node d[3];
  mat_vec(g, f->R, v, d);
  for (int i = 0; i < 3; i++) out[i] = mbd_sym_add(g, f->o[i], d[i]);
}

void cmp_body_frame(const compiler *c, int b, cmp_frame *f)
{
  memset(f, 0, sizeof *f);
  if (b < 0) {
    mbd_node z = mbd_sym_const(c->g, 0.0);
    f->o[0] = f->o[1] = f->o[2] = f->th = z;
    f->w[0] = f->w[1] = f->w[2] = z;
    f->planar = 1;
    return;
  }
  f->o[0] = c->ox[b];
  f->o[1] = c->oy[b];
  f->o[2] = c->oz ? c->oz[b] : MBD_NODE_ERR;
  f->th = c->th[b];
  f->planar = c->planar ? c->planar[b] : 1;
  if (!f->planar)
    for (int i = 0; i < 9; i++) f->R[i] = c->R[9 * b + i];
  if (c->w)
    for (int i = 0; i < 3; i++) f->w[i] = c->w[3 * b + i];
  if (c->spin && c->spin[b]) {
    f->spin = 1;
    for (int i = 0; i < 9; i++) f->Rs[i] = c->Rs[9 * b + i];
    for (int i = 0; i < 3; i++) {
      f->ws[i] = c->ws[3 * b + i];
      f->wf[i] = c->wf[3 * b + i];
      f->sa[i] = c->sa[3 * b + i];
    }
  }
}

/* v is constant and parallel to the constant axis a */
static int along_axis(mbd_sym *g, const mbd_node *v, const mbd_node *a)
{
  double x[3], y[3];
  for (int i = 0; i < 3; i++)
    if (!mbd_sym_is_const(g, v[i], &x[i]) || !mbd_sym_is_const(g, a[i], &y[i])) return 0;
  return x[1] * y[2] - x[2] * y[1] == 0.0 && x[2] * y[0] - x[0] * y[2] == 0.0 &&
         x[0] * y[1] - x[1] * y[0] == 0.0;
}

void cmp_body_direction(compiler *c, int b, const mbd_node *v, mbd_node *out)
{
  cmp_frame f;
  mbd_node R[9];
  cmp_body_frame(c, b, &f);
  if (f.spin && along_axis(c->g, v, f.sa)) memcpy(R, f.Rs, sizeof R);
  else cmp_frame_matrix(c, &f, R);
  mat_vec(c->g, R, v, out);
}

void cmp_body_point(compiler *c, int b, const mbd_node *v, mbd_node *out)
{
  cmp_frame f;
  mbd_node d[3];
  cmp_body_frame(c, b, &f);
  cmp_body_direction(c, b, v, d);
  for (int i = 0; i < 3; i++) out[i] = mbd_sym_add(c->g, f.o[i], d[i]);
}

void cmp_body_omega(compiler *c, int b, mbd_node *out)
{
  cmp_frame f;
  mbd_node R[9];
  cmp_body_frame(c, b, &f);
  if (f.spin) {
    mat_vec(c->g, f.Rs, f.ws, out);
    return;
  }
  cmp_frame_matrix(c, &f, R);
  mat_vec(c->g, R, f.w, out);
}

int cmp_find_body(const mbd_spec *s, const char *name)
{
  if (!name) return -1;
  for (size_t i = 0; i < s->n_bodies; i++)
    if (strcmp(s->bodies[i].name, name) == 0) return (int)i;
  return -1;
}

/* ------------------------------------------------------- joint types */

/* The unit axis of a hinge in a spatial model (default 0 0 1), checked at
 * the default parameters: finite, not zero, of length 1 within 1e-9 (a
 * silent normalisation would hide a typo).  A constant axis is used as
 * given; one that depends on parameters is normalised symbolically, so
 * that a sweep stays on rotations.  *zsign: +-1 for the constant axis
 * (0, 0, +-1), else 0. */
int cmp_unit_axis(compiler *c, char *const axis[3], const mbd_loc *loc, const char *what,
                  const char *name, mbd_node *a, int *zsign)
{
  static const double dz[3] = {0.0, 0.0, 1.0};
  mbd_sym *g = c->g;
  double v[3], n2 = 0.0, cv[3];
  int rc, is_const = 1;
  *zsign = 0;
  if ((rc = cmp_parse_vec3(c, axis, loc, "axis", dz, a))) return rc;
  for (int i = 0; i < 3; i++) {
    if ((rc = cmp_eval_default(c, a[i], &v[i]))) return rc;
    if (!isfinite(v[i]))
      return cmp_loc_err(c, MBD_EMODEL, loc, "%s '%s': attribute axis is not finite", what, name);
    n2 += v[i] * v[i];
    if (!mbd_sym_is_const(g, a[i], &cv[i])) is_const = 0;
  }
  if (n2 == 0.0)
    return cmp_loc_err(c, MBD_EMODEL, loc, "%s '%s': attribute axis is zero", what, name);
  if (fabs(sqrt(n2) - 1.0) > 1e-9)
    return cmp_loc_err(c, MBD_EMODEL, loc,
                       "%s '%s': attribute axis (%.17g, %.17g, %.17g) has length %.17g, not 1: "
                       "an axis must be a unit vector (it is not normalised silently, which "
                       "would hide a typo)",
                       what, name, v[0], v[1], v[2], sqrt(n2));
  if (is_const) {
    if (cv[0] == 0.0 && cv[1] == 0.0 && (cv[2] == 1.0 || cv[2] == -1.0)) *zsign = cv[2] > 0 ? 1 : -1;
    return MBD_OK;
  }
  mbd_node len = mbd_sym_unary(
      g, MBD_OP_SQRT,
      mbd_sym_add(g, mbd_sym_add(g, mbd_sym_mul(g, a[0], a[0]), mbd_sym_mul(g, a[1], a[1])),
                  mbd_sym_mul(g, a[2], a[2])));
  for (int i = 0; i < 3; i++) a[i] = mbd_sym_div(g, a[i], len);
  return cmp_graph_status(c);
}

/* The rotation by q about the unit axis a (Rodrigues, row-major):
 * E = cos q I + sin q [a]x + (1 - cos q) a a^T.  The constant coordinate
 * axes give the elementary rotations directly. */
static void rotation(mbd_sym *g, const mbd_node *a, mbd_node q, mbd_node *E)
{
  mbd_node cq = mbd_sym_unary(g, MBD_OP_COS, q), sq = mbd_sym_unary(g, MBD_OP_SIN, q);
  mbd_node one = mbd_sym_const(g, 1.0), zero = mbd_sym_const(g, 0.0);
  double v[3];
  int k = -1;
  if (mbd_sym_is_const(g, a[0], &v[0]) && mbd_sym_is_const(g, a[1], &v[1]) &&
      mbd_sym_is_const(g, a[2], &v[2]))
    for (int i = 0; i < 3; i++)
      if (fabs(v[i]) == 1.0 && v[(i + 1) % 3] == 0.0 && v[(i + 2) % 3] == 0.0) k = i;
  if (k >= 0) {   /* about +-e_k: cos on the other diagonal, +-sin off it */
    int i = (k + 1) % 3, j = (k + 2) % 3;
    mbd_node s = v[k] > 0 ? sq : mbd_sym_neg(g, sq);
    for (int r = 0; r < 9; r++) E[r] = zero;
    E[4 * k] = one;
    E[4 * i] = cq;
    E[4 * j] = cq;
    E[3 * j + i] = s;
    E[3 * i + j] = mbd_sym_neg(g, s);
    return;
  }
  mbd_node omc = mbd_sym_sub(g, one, cq);
  mbd_node sa[3];
  for (int i = 0; i < 3; i++) sa[i] = mbd_sym_mul(g, sq, a[i]);
  for (int i = 0; i < 3; i++)
    for (int j = 0; j < 3; j++) {
      mbd_node e = mbd_sym_mul(g, omc, mbd_sym_mul(g, a[i], a[j]));
      if (i == j) e = mbd_sym_add(g, cq, e);
      E[3 * i + j] = e;
    }
  /* [a]x = [[0, -a2, a1], [a2, 0, -a0], [-a1, a0, 0]] */
  E[1] = mbd_sym_sub(g, E[1], sa[2]);
  E[2] = mbd_sym_add(g, E[2], sa[1]);
  E[3] = mbd_sym_add(g, E[3], sa[2]);
  E[5] = mbd_sym_sub(g, E[5], sa[0]);
  E[6] = mbd_sym_sub(g, E[6], sa[1]);
  E[7] = mbd_sym_add(g, E[7], sa[0]);
}

void cmp_frame_matrix(compiler *c, const cmp_frame *f, mbd_node *R)
{
  if (!f->planar) {
    memcpy(R, f->R, 9 * sizeof *R);
    return;
  }
  mbd_node ez[3] = {mbd_sym_const(c->g, 0.0), mbd_sym_const(c->g, 0.0), mbd_sym_const(c->g, 1.0)};
  rotation(c->g, ez, f->th, R);
}

/* A hinge turns the frame by its coordinate: in a planar frame about +-z
 * by adding (subtracting) it to the angle th; about another axis the frame
 * becomes R Rot(a, q) and its angular velocity Rot(a, q)^T w + a qd. */
static int hinge_chain(compiler *c, const mbd_spec_joint *sj, int iq, cmp_frame *f)
{
  mbd_sym *g = c->g;
  mbd_node qv = c->q[iq], a[3], E[9], R[9], w[3];
  int rc, zs = 1;
  if (c->dim != 3) {
    f->th = mbd_sym_add(g, f->th, qv);
    return MBD_OK;
  }
  if ((rc = cmp_unit_axis(c, sj->axis, &sj->loc, "hinge", sj->name, a, &zs))) return rc;
  if (f->planar && zs) {
    f->th = zs > 0 ? mbd_sym_add(g, f->th, qv) : mbd_sym_sub(g, f->th, qv);
    f->w[2] = zs > 0 ? mbd_sym_add(g, f->w[2], c->qd[iq]) : mbd_sym_sub(g, f->w[2], c->qd[iq]);
    return cmp_graph_status(c);
  }
  if (f->planar) {   /* leave the plane: R = Rz(th) */
    mbd_node ez[3] = {mbd_sym_const(g, 0.0), mbd_sym_const(g, 0.0), mbd_sym_const(g, 1.0)};
    rotation(g, ez, f->th, f->R);
    f->planar = 0;
  }
  /* the spin frame: the frame before this hinge, if its axis is a
   * constant coordinate axis (E a = a holds structurally only then) */
  {
    double v[3];
    int coord = 1, nz = 0;
    for (int i = 0; i < 3; i++) {
      if (!mbd_sym_is_const(g, a[i], &v[i])) coord = 0;
      else if (v[i] != 0.0) nz++;
    }
    f->spin = coord && nz == 1;
    if (f->spin) {
      memcpy(f->Rs, f->R, sizeof f->Rs);
      for (int i = 0; i < 3; i++) {
        f->ws[i] = mbd_sym_add(g, f->w[i], mbd_sym_mul(g, a[i], c->qd[iq]));
        f->wf[i] = f->w[i];
        f->sa[i] = a[i];
      }
    }
  }
  rotation(g, a, qv, E);
  for (int i = 0; i < 3; i++)
    for (int j = 0; j < 3; j++)
      R[3 * i + j] = mbd_sym_add(g, mbd_sym_add(g, mbd_sym_mul(g, f->R[3 * i], E[j]),
                                                mbd_sym_mul(g, f->R[3 * i + 1], E[3 + j])),
                                 mbd_sym_mul(g, f->R[3 * i + 2], E[6 + j]));
  for (int i = 0; i < 3; i++)   /* E^T w + a qd */
    w[i] = mbd_sym_add(g, mbd_sym_add(g, mbd_sym_add(g, mbd_sym_mul(g, E[i], f->w[0]), mbd_sym_mul(g, E[3 + i], f->w[1])),
                                      mbd_sym_mul(g, E[6 + i], f->w[2])),
                       mbd_sym_mul(g, a[i], c->qd[iq]));
  memcpy(f->R, R, sizeof R);
  memcpy(f->w, w, sizeof w);
  return cmp_graph_status(c);
}

/* A slide moves the frame's origin by its coordinate along its axis. */
static int slide_chain(compiler *c, const mbd_spec_joint *sj, int iq, cmp_frame *f)
{
  static const double dx[3] = {1.0, 0.0, 0.0};
  mbd_sym *g = c->g;
  mbd_node qv = c->q[iq], a[3], d[3], zero = mbd_sym_const(g, 0.0);
  double v[3] = {0.0, 0.0, 0.0};
  int rc, n = c->dim == 3 ? 3 : 2;
  if ((rc = parse_vec_dim(c, sj->axis, &sj->loc, "axis", dx, a))) return rc;
  for (int i = 0; i < n; i++)
    if ((rc = cmp_eval_default(c, a[i], &v[i]))) return rc;
  if (!(isfinite(v[0]) && isfinite(v[1]) && isfinite(v[2])) || sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]) < 1e-12)
    return cmp_loc_err(c, MBD_EMODEL, &sj->loc, "slide joint '%s' has a zero or non-finite axis",
                       sj->name);
  /* unit direction, in the frame of the body before this joint */
  mbd_node l2 = mbd_sym_add(g, mbd_sym_mul(g, a[0], a[0]), mbd_sym_mul(g, a[1], a[1]));
  if (n == 3) l2 = mbd_sym_add(g, l2, mbd_sym_mul(g, a[2], a[2]));
  mbd_node len = mbd_sym_unary(g, MBD_OP_SQRT, l2);
  for (int i = 0; i < n; i++) d[i] = mbd_sym_mul(g, mbd_sym_div(g, a[i], len), qv);
  if (n == 2) {
    mbd_node dx2, dy2;
    cmp_frame_point(g, zero, zero, f->th, d[0], d[1], &dx2, &dy2);
    f->o[0] = mbd_sym_add(g, f->o[0], dx2);
    f->o[1] = mbd_sym_add(g, f->o[1], dy2);
    return MBD_OK;
  }
  cmp_frame o0 = *f;
  o0.o[0] = o0.o[1] = o0.o[2] = zero;
  mbd_node dd[3];
  cmp_frame_apply(c, &o0, d, dd);
  for (int i = 0; i < 3; i++) f->o[i] = mbd_sym_add(g, f->o[i], dd[i]);
  return cmp_graph_status(c);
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

/* ---------------------------------------------------- inertia tensors */

/* Eigenvalues of the symmetric 3 x 3 matrix A (row-major), by Jacobi
 * rotations. */
static void sym3_eigenvalues(const double *A, double *ev)
{
  double a[3][3];
  for (int i = 0; i < 3; i++)
    for (int j = 0; j < 3; j++) a[i][j] = A[3 * i + j];
  for (int sweep = 0; sweep < 50; sweep++) {
    double off = fabs(a[0][1]) + fabs(a[0][2]) + fabs(a[1][2]);
    if (off == 0.0) break;
    for (int p = 0; p < 2; p++)
      for (int q = p + 1; q < 3; q++) {
        if (a[p][q] == 0.0) continue;
        double th = (a[q][q] - a[p][p]) / (2.0 * a[p][q]);
        double t = (th >= 0 ? 1.0 : -1.0) / (fabs(th) + sqrt(th * th + 1.0));
        double cs = 1.0 / sqrt(t * t + 1.0), sn = t * cs;
        for (int k = 0; k < 3; k++) {   /* A <- A J */
          double akp = a[k][p], akq = a[k][q];
          a[k][p] = cs * akp - sn * akq;
          a[k][q] = sn * akp + cs * akq;
        }
        for (int k = 0; k < 3; k++) {   /* A <- J^T A */
          double apk = a[p][k], aqk = a[q][k];
          a[p][k] = cs * apk - sn * aqk;
          a[q][k] = sn * apk + cs * aqk;
        }
      }
  }
  for (int i = 0; i < 3; i++) ev[i] = a[i][i];
}

/* The inertia tensor of a spatial <inertial> about its centre of mass in
 * the body frame (row-major): three principal moments or the six entries
 * Ixx Iyy Izz Ixy Ixz Iyz (entries of the tensor, not negated products of
 * inertia).  Checked at the default parameters: finite, positive definite
 * (or zero: a point mass) and the triangle inequality of the principal
 * moments. */
static int inertia_tensor(compiler *c, const mbd_spec_mass *sm, mbd_node *I)
{
  static const int at[6][2] = {{0, 0}, {1, 1}, {2, 2}, {0, 1}, {0, 2}, {1, 2}};
  double v[9] = {0}, ev[3];
  int rc, zero = 1;
  for (int i = 0; i < 9; i++) I[i] = mbd_sym_const(c->g, 0.0);
  if (sm->n_inertia != 3 && sm->n_inertia != 6)
    return cmp_loc_err(c, MBD_ESCHEMA, &sm->loc, "attribute inertia: expected 3 or 6 values in a spatial model");
  for (int k = 0; k < sm->n_inertia; k++) {
    mbd_node e;
    double x;
    if ((rc = cmp_parse(c, sm->inertia_v[k], &sm->loc, "inertia", &e))) return rc;
    if ((rc = cmp_eval_default(c, e, &x))) return rc;
    if (!isfinite(x))
      return cmp_loc_err(c, MBD_EMODEL, &sm->loc, "attribute inertia: component %d (%s) is not finite",
                         k + 1, sm->inertia_v[k]);
    int i = at[k][0], j = at[k][1];
    I[3 * i + j] = I[3 * j + i] = e;
    v[3 * i + j] = v[3 * j + i] = x;
    if (x != 0.0) zero = 0;
  }
  if (zero) return MBD_OK;
  sym3_eigenvalues(v, ev);
  double big = fmax(fabs(ev[0]), fmax(fabs(ev[1]), fabs(ev[2])));
  for (int i = 0; i < 3; i++)
    if (!(ev[i] > 1e-12 * big))
      return cmp_loc_err(c, MBD_EMODEL, &sm->loc,
                         "attribute inertia \"%s\": the inertia tensor is not positive definite "
                         "(principal moments %.6g, %.6g, %.6g)",
                         sm->inertia, ev[0], ev[1], ev[2]);
  for (int i = 0; i < 3; i++)
    if (ev[i] > (ev[(i + 1) % 3] + ev[(i + 2) % 3]) * (1.0 + 1e-12))
      return cmp_loc_err(c, MBD_EMODEL, &sm->loc,
                         "attribute inertia \"%s\": the principal moments %.6g, %.6g, %.6g break the "
                         "triangle inequality (%.6g > %.6g + %.6g): no rigid body has them",
                         sm->inertia, ev[0], ev[1], ev[2], ev[i], ev[(i + 1) % 3], ev[(i + 2) % 3]);
  return MBD_OK;
}

/* ---------------------------------------------------- body frames, masses */

/* The inertia tensor I (row-major) is symmetric about the constant
 * coordinate axis a: diagonal, with the same expression for the two
 * moments across the axis.  Then E I E^T = I for every rotation E about a,
 * so the rotational energy may be taken in the spin frame (Rs, ws): the
 * same numbers, without the spin angle. */
static int spin_symmetric(mbd_sym *g, const mbd_node *I, const mbd_node *a)
{
  double v;
  int k = -1;
  for (int i = 0; i < 3; i++)
    if (mbd_sym_is_const(g, a[i], &v) && v != 0.0) k = i;
  if (k < 0) return 0;
  for (int i = 0; i < 3; i++)
    for (int j = 0; j < 3; j++)
      if (i != j && !(mbd_sym_is_const(g, I[3 * i + j], &v) && v == 0.0)) return 0;
  int i = (k + 1) % 3, j = (k + 2) % 3;
  return I[4 * i] == I[4 * j];
}

int cmp_compile_bodies(compiler *c)
{
  const mbd_spec *s = c->spec;
  mbd_model *m = c->m;
  mbd_sym *g = c->g;
  int rc, iq = 0, d3 = c->dim == 3;
  size_t nb = s->n_bodies;

  m->nbody = (int)nb;
  m->bodies = mbd_calloc(nb + 1, sizeof *m->bodies);
  c->ox = mbd_calloc(nb + 1, sizeof *c->ox);
  c->oy = mbd_calloc(nb + 1, sizeof *c->oy);
  c->th = mbd_calloc(nb + 1, sizeof *c->th);
  c->planar = mbd_calloc(nb + 1, sizeof *c->planar);
  if (!m->bodies || !c->ox || !c->oy || !c->th || !c->planar)
    return mbd_err_set(c->err, MBD_ENOMEM, "out of memory");
  if (d3) {
    c->oz = mbd_calloc(nb + 1, sizeof *c->oz);
    c->R = mbd_calloc(9 * nb + 1, sizeof *c->R);
    c->w = mbd_calloc(3 * nb + 1, sizeof *c->w);
    c->spin = mbd_calloc(nb + 1, sizeof *c->spin);
    c->Rs = mbd_calloc(9 * nb + 1, sizeof *c->Rs);
    c->ws = mbd_calloc(3 * nb + 1, sizeof *c->ws);
    c->wf = mbd_calloc(3 * nb + 1, sizeof *c->wf);
    c->sa = mbd_calloc(3 * nb + 1, sizeof *c->sa);
    if (!c->oz || !c->R || !c->w || !c->spin || !c->Rs || !c->ws || !c->wf || !c->sa)
      return mbd_err_set(c->err, MBD_ENOMEM, "out of memory");
  }
  long dup = cmp_first_duplicate(s->bodies, nb, sizeof *s->bodies, offsetof(mbd_spec_body, name));
  if (dup == -2) return mbd_err_set(c->err, MBD_ENOMEM, "out of memory");

  for (size_t b = 0; b < nb; b++) {
    static const double d0[3] = {0.0, 0.0, 0.0};
    const mbd_spec_body *sb = &s->bodies[b];
    if ((long)b == dup)
      return cmp_loc_err(c, MBD_ENAME, &sb->loc, "duplicate body name '%s'", sb->name);
    m->bodies[b].name = mbd_strdup(sb->name);
    if (!m->bodies[b].name) return mbd_err_set(c->err, MBD_ENOMEM, "out of memory");
    m->bodies[b].parent = sb->parent;
    cmp_frame f;
    mbd_node p[3], o[3];
    cmp_body_frame(c, sb->parent, &f);
    if ((rc = parse_vec_dim(c, sb->pos, &sb->loc, "pos", d0, p))) return rc;
    cmp_frame_apply(c, &f, p, o);
    f.o[0] = o[0];
    f.o[1] = o[1];
    if (d3) f.o[2] = o[2];
    for (size_t k = 0; k < sb->n_joints; k++) {
      const mbd_spec_joint *sj = &sb->joints[k];
      const cmp_joint_kind *jk = cmp_joint_kind_of(sj->type);
      if (!jk) return cmp_loc_err(c, MBD_ESCHEMA, &sj->loc, "joint '%s' of unknown type %d", sj->name, (int)sj->type);
      if ((rc = jk->chain(c, sj, iq++, &f))) return rc;
    }
    c->ox[b] = f.o[0];
    c->oy[b] = f.o[1];
    c->planar[b] = (unsigned char)f.planar;
    /* the drawing's angle of a spatial frame: the projected body x axis */
    c->th[b] = f.planar ? f.th : mbd_sym_binary(g, MBD_OP_ATAN2, f.R[3], f.R[0]);
    if (d3) {
      c->oz[b] = f.o[2];
      for (int i = 0; i < 9; i++) c->R[9 * b + i] = f.planar ? MBD_NODE_ERR : f.R[i];
      for (int i = 0; i < 3; i++) c->w[3 * b + i] = f.w[i];
      c->spin[b] = (unsigned char)(!f.planar && f.spin);
      if (c->spin[b]) {
        for (int i = 0; i < 9; i++) c->Rs[9 * b + i] = f.Rs[i];
        for (int i = 0; i < 3; i++) {
          c->ws[3 * b + i] = f.ws[i];
          c->wf[3 * b + i] = f.wf[i];
          c->sa[3 * b + i] = f.sa[i];
        }
      }
    }
    /* mass elements */
    int n_inertial = 0;
    for (size_t k = 0; k < sb->n_masses; k++) {
      const mbd_spec_mass *sm = &sb->masses[k];
      mbd_node mass, inertia = MBD_NODE_ERR, cv[3], x[3], I[9];
      double vm, vi = 0.0;
      if ((rc = cmp_parse(c, sm->mass, &sm->loc, "mass", &mass))) return rc;
      if ((rc = cmp_eval_default(c, mass, &vm))) return rc;
      if (!isfinite(vm) || vm < 0.0)
        return cmp_loc_err(c, MBD_EMODEL, &sm->loc, "mass %s = %g must be finite and >= 0",
                       sm->mass, vm);
      if (sm->inertia) {
        n_inertial++;
        if (d3) {
          if ((rc = inertia_tensor(c, sm, I))) return rc;
          inertia = I[8];
        } else {
          if ((rc = cmp_parse(c, sm->inertia, &sm->loc, "inertia", &inertia))) return rc;
          if ((rc = cmp_eval_default(c, inertia, &vi))) return rc;
          if (!isfinite(vi) || vi < 0.0)
            return cmp_loc_err(c, MBD_EMODEL, &sm->loc, "inertia %s = %g must be finite and >= 0",
                           sm->inertia, vi);
        }
      }
      if ((rc = parse_vec_dim(c, sm->pos, &sm->loc, sm->inertia ? "com" : "pos", d0, cv))) return rc;
      cmp_frame_apply(c, &f, cv, x);
      if ((rc = push_x(c, x[0], mass, 0, (int)b)) || (rc = push_x(c, x[1], mass, 1, (int)b))) return rc;
      if (d3 && (rc = push_x(c, x[2], mass, 3, (int)b))) return rc;
      if ((rc = push_draw_mass(c, x, (int)b, vm))) return rc;
      if (!sm->inertia) continue;
      /* a planar frame turns about z alone: its rotation is the angle th
       * with the moment Izz (the products Ixz, Iyz do no work) */
      if (f.planar) {
        if ((rc = push_x(c, f.th, inertia, 2, (int)b))) return rc;
      } else if ((rc = c->spin[b] && spin_symmetric(c->g, I, f.sa) ? push_w(c, f.ws, f.wf, I, (int)b)
                                                                     : push_w(c, f.w, NULL, I, (int)b))) {
        return rc;
      }
    }
    m->bodies[b].has_inertia = n_inertial > 0;
    m->bodies[b].n_masses = (int)sb->n_masses;
  }
  return cmp_graph_status(c);
}
