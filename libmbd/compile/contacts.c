/* libmbd/compile/contacts.c — contacts and stops: each kind's constraint
 * components g(q) (one table entry per kind), their drawing, and the
 * release links between contacts. */
#include "libmbd/compile/compiler.h"

#include <math.h>
#include <stdio.h>
#include <string.h>

#include "libmbd/util/alloc.h"

/* ------------------------------------------------------ contact kinds */

/* A contact kind: its name, and its constraint components: rows appends
 * them to gc at *ncomp (advancing it), sets the body or coordinate each
 * depends on (c->gc_body, c->gc_q), mc->ncomp and the kind's flags, and
 * the drawing c->dc[3 i ..].  A velocity-level component puts 0 into gc,
 * its velocity expression (linear in qd) into c->gc_vel and sets
 * m->comp_velocity; component 0, the normal gap, is always a position
 * function. */
typedef struct {
  const char *name;
  int (*rows)(compiler *c, const mbd_spec_contact *sc, size_t i, mbd_contact *mc, mbd_node *gc,
              int *ncomp);
} contact_kind;

/* The time derivative of the position expression e(q): sum_j de/dq_j qd_j
 * over the coordinates e depends on (found in one sweep of its graph). */
static int time_derivative(compiler *c, mbd_node e, mbd_node *out)
{
  mbd_sym *g = c->g;
  int nv = mbd_sym_var_count(g), rc;
  unsigned char *used = mbd_calloc((size_t)nv + 1, 1);
  mbd_node s = mbd_sym_const(g, 0.0);
  if (!used) return mbd_err_set(c->err, MBD_ENOMEM, "out of memory");
  if ((rc = mbd_sym_vars_used(g, 1, &e, used))) {
    mbd_free(used);
    return mbd_err_set(c->err, rc, "out of memory");
  }
  for (int j = 0; j < c->m->nq; j++)
    if (used[mbd_sym_var_index(g, c->q[j])])
      s = mbd_sym_add(g, s, mbd_sym_mul(g, mbd_sym_diff(g, e, c->q[j]), c->qd[j]));
  mbd_free(used);
  *out = s;
  return cmp_graph_status(c);
}

/* The 3D drawing of contact i in a spatial model (c->dc3, 11 entries; see
 * model.h, draw3_contacts): the shape's centre ctr, its world axis a (NULL:
 * none, a sphere or a point), radius R and tube rho (MBD_NODE_ERR: 0) and
 * the contact point p.  Nothing in a planar model. */
static void draw3(compiler *c, size_t i, const mbd_node *ctr, const mbd_node *a, mbd_node R, mbd_node rho,
                  const mbd_node *p)
{
  mbd_node *o, z;
  if (!c->dc3) return;
  o = c->dc3 + 11 * i;
  z = mbd_sym_const(c->g, 0.0);
  for (int j = 0; j < 3; j++) {
    o[j] = ctr[j];
    o[3 + j] = a ? a[j] : z;
    o[8 + j] = p[j];
  }
  o[6] = R == MBD_NODE_ERR ? z : R;
  o[7] = rho == MBD_NODE_ERR ? z : rho;
}

/* A rolling circle on the slope: the normal gap (eq 3) and rolling without
 * slip (eq 4), generalised; two components in the body's frame.  With
 * rolling="velocity" the second is velocity-level: the same no-slip
 * condition on the velocities, v = d(x_c + r theta)/dt = 0, with no
 * position function and no anchor (the way 3D rolling must be imposed). */
static int circle_rows(compiler *c, const mbd_spec_contact *sc, size_t i, mbd_contact *mc, mbd_node *gc,
                       int *ncomp)
{
  mbd_sym *g = c->g;
  int rc, k = *ncomp;
  mbd_node cx, cy, r, x, y;
  double vr;
  int b = sc->body;
  /* a circle rolls in its body's x-y plane on the slope: in a spatial
   * model its body must turn about z alone (the centre's z is then only
   * where that plane is) */
  if (c->planar && !c->planar[b])
    return cmp_loc_err(c, MBD_EMODEL, &sc->loc,
                       "contact '%s': a circle needs a body that turns about z alone, and body '%s' "
                       "has a hinge about another axis on its chain (the 3D feet are the shapes point, "
                       "sphere and disc/torus)",
                       sc->name, c->spec->bodies[b].name);
  if ((rc = cmp_parse_vec(c, sc->center, &sc->loc, "center", 0.0, 0.0, &cx, &cy))) return rc;
  mbd_node cz = c->dim == 3 ? mbd_sym_const(g, 0.0) : MBD_NODE_ERR;
  if (c->dim == 3 && sc->center[2] && (rc = cmp_parse(c, sc->center[2], &sc->loc, "center", &cz))) return rc;
  if ((rc = cmp_parse(c, sc->radius, &sc->loc, "radius", &r))) return rc;
  if ((rc = cmp_eval_default(c, r, &vr))) return rc;
  if (!isfinite(vr) || vr < 0.0)
    return cmp_loc_err(c, MBD_EMODEL, &sc->loc, "radius %s = %g must be finite and >= 0",
                       sc->radius, vr);
  cmp_frame_point(g, c->ox[b], c->oy[b], c->th[b], cx, cy, &x, &y);
  /* normal gap (eq 3) and rolling without slip (eq 4), generalised */
  c->dc[3 * i] = x;
  c->dc[3 * i + 1] = y;
  c->dc[3 * i + 2] = r;
  if (c->dim == 3) {
    /* the 3D drawing: the circle in the body's x-y plane at its centre's
     * z, touching the slope below the centre */
    mbd_node cb[3] = {cx, cy, cz}, ez[3], ctr[3], a[3], p[3];
    ez[0] = ez[1] = mbd_sym_const(g, 0.0);
    ez[2] = mbd_sym_const(g, 1.0);
    cmp_body_point(c, b, cb, ctr);
    cmp_body_direction(c, b, ez, a);
    p[0] = ctr[0];
    p[1] = mbd_sym_sub(g, ctr[1], r);
    p[2] = ctr[2];
    draw3(c, i, ctr, a, r, MBD_NODE_ERR, p);
  }
  c->gc_body[k] = c->gc_body[k + 1] = b;
  gc[k++] = mbd_sym_sub(g, mbd_sym_sub(g, y, r), c->floor[i]);   /* above the floor under it */
  if (sc->rolling_velocity) {
    if ((rc = time_derivative(c, mbd_sym_add(g, x, mbd_sym_mul(g, r, c->th[b])), &c->gc_vel[k])))
      return rc;
    c->m->comp_velocity[k] = 1;
    c->m->n_velocity++;
    gc[k++] = mbd_sym_const(g, 0.0);
  } else {
    gc[k++] = mbd_sym_sub(g, mbd_sym_add(g, x, mbd_sym_mul(g, r, c->th[b])), c->anchor[i]);
  }
  mc->ncomp = 2;
  mc->n_anchor = 1;   /* its foothold, or (rolling on the velocities) its footprint */
  mc->is_foot = 1;
  *ncomp = k;
  return MBD_OK;
}

/* ------------------------------------------ spatial feet on the slope */

/* a x b */
static void cross(mbd_sym *g, const mbd_node *a, const mbd_node *b, mbd_node *out)
{
  out[0] = mbd_sym_sub(g, mbd_sym_mul(g, a[1], b[2]), mbd_sym_mul(g, a[2], b[1]));
  out[1] = mbd_sym_sub(g, mbd_sym_mul(g, a[2], b[0]), mbd_sym_mul(g, a[0], b[2]));
  out[2] = mbd_sym_sub(g, mbd_sym_mul(g, a[0], b[1]), mbd_sym_mul(g, a[1], b[0]));
}

/* A length attribute (radius, tube): finite and >= 0 at the defaults; an
 * absent one (text NULL) is 0. */
static int length_attr(compiler *c, const mbd_spec_contact *sc, const char *text, const char *attr,
                       mbd_node *out)
{
  double v;
  int rc;
  if (!text) {
    *out = mbd_sym_const(c->g, 0.0);
    return MBD_OK;
  }
  if ((rc = cmp_parse(c, text, &sc->loc, attr, out))) return rc;
  if ((rc = cmp_eval_default(c, *out, &v))) return rc;
  if (!isfinite(v) || v < 0.0)
    return cmp_loc_err(c, MBD_EMODEL, &sc->loc, "contact '%s': %s %s = %g must be finite and >= 0",
                       sc->name, attr, text, v);
  return MBD_OK;
}

/* A spatial foot whose contact point is p = ctr + r (world, slope frame: x
 * downhill, y the floor normal n, z lateral): the normal gap p_y
 * (holonomic) and rolling without slip on the velocities, the material
 * point's velocity v_p = v_ctr + omega x r with v_p.x = 0 and v_p.z = 0
 * (two velocity-level rows).  omega is built from the body-frame angular
 * velocity (in the spin frame where there is one), so a wheel's spin angle
 * does not appear.  Draws the contact point (p_x, p_y, 0). */
static int rolling_foot(compiler *c, const mbd_spec_contact *sc, size_t i, mbd_contact *mc,
                        mbd_node *gc, int *ncomp, const mbd_node *ctr, const mbd_node *r,
                        const mbd_node *axis, mbd_node radius, mbd_node tube)
{
  mbd_sym *g = c->g;
  int rc, k = *ncomp, b = sc->body;
  mbd_node p[3], w[3], wr[3], vc;
  for (int j = 0; j < 3; j++) p[j] = mbd_sym_add(g, ctr[j], r[j]);
  cmp_body_omega(c, b, w);
  cross(g, w, r, wr);
  c->dc[3 * i] = p[0];
  c->dc[3 * i + 1] = p[1];
  c->dc[3 * i + 2] = mbd_sym_const(g, 0.0);
  draw3(c, i, ctr, axis, radius, tube, p);
  c->gc_body[k] = c->gc_body[k + 1] = c->gc_body[k + 2] = b;
  gc[k++] = mbd_sym_sub(g, p[1], c->floor[i]);   /* above the floor under it */
  for (int j = 0; j < 3; j += 2) {
    if ((rc = time_derivative(c, ctr[j], &vc))) return rc;
    c->gc_vel[k] = mbd_sym_add(g, vc, wr[j]);
    c->m->comp_velocity[k] = 1;
    c->m->n_velocity++;
    gc[k++] = mbd_sym_const(g, 0.0);
  }
  mc->ncomp = 3;
  mc->n_anchor = 1;   /* its footprint, used by no equation */
  mc->is_foot = 1;
  *ncomp = k;
  return cmp_graph_status(c);
}

/* A disc (torus): a wheel of radius R about the body-frame unit axis
 * through its centre, with tube radius rho >= 0 (0: a knife edge).  With
 * the world axis a = R_b axis and u = n - (n.a) a, the contact point is
 * p = c - R u/|u| - rho n, |u| = sqrt(1 - a_y^2): undefined where a is
 * along n (the engine names the contact there). */
static int disc_rows(compiler *c, const mbd_spec_contact *sc, size_t i, mbd_contact *mc, mbd_node *gc,
                     int *ncomp)
{
  static const double d0[3] = {0.0, 0.0, 0.0};
  mbd_sym *g = c->g;
  mbd_node cb[3], ab[3], ctr[3], a[3], R, rho, r[3];
  int rc, zs;
  if ((rc = cmp_parse_vec3(c, sc->center, &sc->loc, "center", d0, cb))) return rc;
  if ((rc = cmp_unit_axis(c, sc->axis, &sc->loc, "contact", sc->name, ab, &zs))) return rc;
  if ((rc = length_attr(c, sc, sc->radius, "radius", &R))) return rc;
  if ((rc = length_attr(c, sc, sc->tube, "tube", &rho))) return rc;
  cmp_body_point(c, sc->body, cb, ctr);
  cmp_body_direction(c, sc->body, ab, a);
  mbd_node s = mbd_sym_unary(g, MBD_OP_SQRT, mbd_sym_sub(g, mbd_sym_const(g, 1.0), mbd_sym_mul(g, a[1], a[1])));
  mbd_node f = mbd_sym_div(g, mbd_sym_mul(g, R, a[1]), s);   /* R a_y / |u| */
  r[0] = mbd_sym_mul(g, f, a[0]);
  r[1] = mbd_sym_neg(g, mbd_sym_add(g, mbd_sym_mul(g, R, s), rho));
  r[2] = mbd_sym_mul(g, f, a[2]);
  return rolling_foot(c, sc, i, mc, gc, ncomp, ctr, r, a, R, rho);
}

/* A sphere of radius R about its centre: p = c - R n. */
static int sphere_rows(compiler *c, const mbd_spec_contact *sc, size_t i, mbd_contact *mc,
                       mbd_node *gc, int *ncomp)
{
  static const double d0[3] = {0.0, 0.0, 0.0};
  mbd_sym *g = c->g;
  mbd_node cb[3], ctr[3], R, r[3];
  int rc;
  if ((rc = cmp_parse_vec3(c, sc->center, &sc->loc, "center", d0, cb))) return rc;
  if ((rc = length_attr(c, sc, sc->radius, "radius", &R))) return rc;
  cmp_body_point(c, sc->body, cb, ctr);
  r[0] = r[2] = mbd_sym_const(g, 0.0);
  r[1] = mbd_sym_neg(g, R);
  return rolling_foot(c, sc, i, mc, gc, ncomp, ctr, r, NULL, R, MBD_NODE_ERR);
}

/* A point foot: the body point p (center, body frame) pinned where it
 * lands, holonomic: the normal gap p_y and no slip along x and z as
 * positions, p_x − a_x and p_z − a_z, with the two anchors (a_x, a_z) set
 * when the contact becomes active (mbd_anchor_contact).  Draws (p_x, p_y, 0). */
static int point_rows(compiler *c, const mbd_spec_contact *sc, size_t i, mbd_contact *mc, mbd_node *gc,
                      int *ncomp)
{
  static const double d0[3] = {0.0, 0.0, 0.0};
  mbd_sym *g = c->g;
  mbd_node cb[3], p[3];
  char buf[32];
  int rc, k = *ncomp, b = sc->body, nc = c->m->nc;
  if ((rc = cmp_parse_vec3(c, sc->center, &sc->loc, "center", d0, cb))) return rc;
  cmp_body_point(c, b, cb, p);
  snprintf(buf, sizeof buf, "@anchor%zu.z", i);   /* not a parsable name */
  c->anchor[nc + i] = mbd_sym_var(g, buf);
  c->dc[3 * i] = p[0];
  c->dc[3 * i + 1] = p[1];
  c->dc[3 * i + 2] = mbd_sym_const(g, 0.0);
  draw3(c, i, p, NULL, MBD_NODE_ERR, MBD_NODE_ERR, p);
  c->gc_body[k] = c->gc_body[k + 1] = c->gc_body[k + 2] = b;
  gc[k++] = mbd_sym_sub(g, p[1], c->floor[i]);   /* above the floor under it */
  gc[k++] = mbd_sym_sub(g, p[0], c->anchor[i]);
  gc[k++] = mbd_sym_sub(g, p[2], c->anchor[nc + i]);
  mc->ncomp = 3;
  mc->n_anchor = 2;
  mc->anchor_z = 1;   /* a_z: lateral (a mirrored section negates it) */
  mc->is_foot = 1;
  *ncomp = k;
  return cmp_graph_status(c);
}

/* A joint stop: the gap is the joint's coordinate past its limit (min or
 * max); one component that depends on that coordinate alone. */
static int stop_rows(compiler *c, const mbd_spec_contact *sc, size_t i, mbd_contact *mc, mbd_node *gc,
                     int *ncomp)
{
  const mbd_spec *s = c->spec;
  mbd_sym *g = c->g;
  int rc, k = *ncomp;
  const name_entry *e = sc->joint ? cmp_find_name(c, sc->joint) : NULL;
  mbd_node lim;
  if (!e || e->kind != NAME_COORD)
    return cmp_loc_err(c, MBD_ENAME, &sc->loc, "stop '%s': no joint named '%s'", sc->name,
                       sc->joint ? sc->joint : "");
  if ((sc->min != NULL) == (sc->max != NULL))
    return cmp_loc_err(c, MBD_ESCHEMA, &sc->loc, "stop '%s' needs exactly one of min and max",
                       sc->name);
  if ((rc = cmp_parse(c, sc->min ? sc->min : sc->max, &sc->loc, sc->min ? "min" : "max", &lim)))
    return rc;
  c->gc_body[k] = -1;
  c->gc_q[k] = e->index;
  gc[k++] = sc->min ? mbd_sym_sub(g, c->q[e->index], lim)
                        : mbd_sym_sub(g, lim, c->q[e->index]);
  /* the gap is the joint's coordinate: an angle for a hinge (an angular joint type) */
  for (size_t b = 0; b < s->n_bodies; b++)
    for (size_t j = 0; j < s->bodies[b].n_joints; j++)
      if (s->bodies[b].joints[j].name && strcmp(s->bodies[b].joints[j].name, sc->joint) == 0) {
        const cmp_joint_kind *jk = cmp_joint_kind_of(s->bodies[b].joints[j].type);
        mc->angular = jk && jk->angular;
      }
  mc->ncomp = 1;
  mc->n_anchor = 0;
  mc->is_foot = 0;
  c->dc[3 * i] = c->ox[sc->body];
  c->dc[3 * i + 1] = c->oy[sc->body];
  c->dc[3 * i + 2] = mbd_sym_const(g, 0.0);
  if (c->dc3) {
    mbd_node o[3] = {c->ox[sc->body], c->oy[sc->body], c->oz[sc->body]};
    draw3(c, i, o, NULL, MBD_NODE_ERR, MBD_NODE_ERR, o);
  }
  *ncomp = k;
  return MBD_OK;
}

/* One entry per contact kind, indexed by mbd_contact_kind: a new contact
 * shape is its rows function and its entry here. */
static const contact_kind contact_kinds[] = {
  [MBD_CONTACT_CIRCLE] = {"circle", circle_rows},
  [MBD_CONTACT_STOP] = {"stop", stop_rows},
  [MBD_CONTACT_DISC] = {"disc", disc_rows},
  [MBD_CONTACT_SPHERE] = {"sphere", sphere_rows},
  [MBD_CONTACT_POINT] = {"point", point_rows},
};

/* The table entry of a contact kind, NULL if there is none. */
static const contact_kind *contact_kind_of(mbd_contact_kind kind)
{
  if ((unsigned)kind >= sizeof contact_kinds / sizeof contact_kinds[0] || !contact_kinds[kind].rows)
    return NULL;
  return &contact_kinds[kind];
}

/* ------------------------------------------------------------ contacts */

/* The attribute mu: a friction coefficient, an expression of parameters,
 * finite and >= 0 at the defaults (the simulation checks it again at the
 * parameters of each run); mc->mu is its aux output, -1 without one. */
static int friction_coefficient(compiler *c, const mbd_spec_contact *sc, mbd_contact *mc)
{
  mbd_node e;
  double v;
  int rc, allow = c->allow_state;
  mc->mu = -1;
  if (!sc->mu) return MBD_OK;
  if (mc->ncomp < 2)
    return cmp_loc_err(c, MBD_ESCHEMA, &sc->loc, "contact '%s': mu needs a contact with a "
                       "tangential force (a foot)", sc->name);
  c->allow_state = 0;
  rc = cmp_parse(c, sc->mu, &sc->loc, "mu", &e);
  c->allow_state = allow;
  if (rc || (rc = cmp_eval_default(c, e, &v))) return rc;
  if (!isfinite(v) || v < 0.0) {
    char b[32];
    snprintf(b, sizeof b, "%g", v);
    return cmp_loc_err(c, MBD_EMODEL, &sc->loc,
                       "contact '%s': friction coefficient mu=\"%s\" = %s must be finite and >= 0",
                       sc->name, sc->mu, isnan(v) ? "NaN (not a number)" : b);
  }
  mc->mu = c->m->n_mu;
  c->mu[c->m->n_mu++] = e;
  if (sc->slide) {
    /* the sliding mode replaces one tangential row by the friction force:
     * a planar circle (a spatial foot's two rows and its slip direction are
     * not modelled) */
    if (c->dim == 3 || sc->kind != MBD_CONTACT_CIRCLE || mc->ncomp != 2)
      return cmp_loc_err(c, MBD_EMODEL, &sc->loc, "contact '%s': slide=\"coulomb\" is modelled "
                         "for a circle in a planar model only (this %s is in a %s model)",
                         sc->name, contact_kinds[sc->kind].name, c->dim == 3 ? "spatial" : "planar");
    mc->slide = 1;
  }
  return MBD_OK;
}

int cmp_compile_contacts(compiler *c, mbd_node **gout)
{
  const mbd_spec *s = c->spec;
  mbd_model *m = c->m;
  int rc, ncomp = 0;
  mbd_node *gc;

  m->nc = (int)s->n_contacts;
  m->contacts = mbd_calloc(s->n_contacts + 1, sizeof *m->contacts);
  gc = mbd_calloc(3 * s->n_contacts + 1, sizeof *gc);
  *gout = gc;
  c->dc = mbd_calloc(3 * s->n_contacts + 1, sizeof *c->dc);
  c->gc_body = mbd_calloc(3 * s->n_contacts + 1, sizeof *c->gc_body);
  c->gc_q = mbd_calloc(3 * s->n_contacts + 1, sizeof *c->gc_q);
  c->gc_vel = mbd_calloc(3 * s->n_contacts + 1, sizeof *c->gc_vel);
  c->mu = mbd_calloc(s->n_contacts + 1, sizeof *c->mu);
  m->comp_velocity = mbd_calloc(3 * s->n_contacts + 1, 1);
  if (c->dim == 3) c->dc3 = mbd_calloc(11 * s->n_contacts + 1, sizeof *c->dc3);
  if (!m->contacts || !gc || !c->dc || !c->gc_body || !c->gc_q || !c->gc_vel || !c->mu ||
      !m->comp_velocity || (c->dim == 3 && !c->dc3))
    return mbd_err_set(c->err, MBD_ENOMEM, "out of memory");
  long dup = cmp_first_duplicate(s->contacts, s->n_contacts, sizeof *s->contacts,
                             offsetof(mbd_spec_contact, name));
  if (dup == -2) return mbd_err_set(c->err, MBD_ENOMEM, "out of memory");
  for (size_t i = 0; i < s->n_contacts; i++) {
    const mbd_spec_contact *sc = &s->contacts[i];
    mbd_contact *mc = &m->contacts[i];
    if ((long)i == dup)
      return cmp_loc_err(c, MBD_ENAME, &sc->loc, "duplicate contact name '%s'", sc->name);
    if (sc->body < 0 || (size_t)sc->body >= s->n_bodies)
      return cmp_loc_err(c, MBD_ENAME, &sc->loc, "contact '%s' is not on a known body", sc->name);
    mc->name = mbd_strdup(sc->name);
    if (!mc->name) return mbd_err_set(c->err, MBD_ENOMEM, "out of memory");
    mc->kind = sc->kind;
    mc->body = sc->body;
    mc->liftoff = sc->liftoff;
    mc->guard = -1;
    mc->comp0 = ncomp;
    mc->line = sc->loc.line;
    mc->anchor_z = -1;
    const contact_kind *ck = contact_kind_of(sc->kind);
    if (!ck) return cmp_loc_err(c, MBD_ESCHEMA, &sc->loc, "contact '%s' of unknown kind %d", sc->name, (int)sc->kind);
    if ((rc = ck->rows(c, sc, i, mc, gc, &ncomp))) return rc;
    if ((rc = friction_coefficient(c, sc, mc))) return rc;
    mc->anchor0 = m->n_anchor;
    m->n_anchor += mc->n_anchor;
  }
  m->ncomp = ncomp;
  for (size_t i = 0; i < s->n_contacts; i++) {
    const mbd_spec_contact *sc = &s->contacts[i];
    m->contacts[i].release_with = -1;
    if (!sc->release) continue;
    int r = mbd_model_find_contact(m, sc->release);
    if (r < 0 || r == (int)i)
      return cmp_loc_err(c, MBD_ENAME, &sc->loc, "stop '%s': release names no other contact ('%s')",
                     sc->name, sc->release);
    m->contacts[i].release_with = r;
  }
  return cmp_graph_status(c);
}
