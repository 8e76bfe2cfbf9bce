/* libmbd/xml/spec.h — the editable model description (mbd_spec).
 *
 * The XML reader fills it; the compiler (libmbd/compile) turns it into the
 * immutable mbd_model.  Every numeric field is kept as expression TEXT (parsed
 * by the compiler against the parameters and coordinates), together with the
 * location it came from, so that every later error can name file, line and
 * element.  Names refer to other items by name; the reader checks only XML
 * structure (against models/mbd.rng) and that required attributes exist; the
 * compiler resolves names and reports unknown ones.
 *
 * All strings are owned by the spec (mbd_malloc'ed); mbd_spec_free releases
 * everything.  Absent optional attributes are NULL. */
#ifndef MBD_XML_SPEC_H
#define MBD_XML_SPEC_H

#include <stddef.h>

#include "libmbd/util/err.h"

typedef struct mbd_loc {
  const char *file;      /* points into mbd_spec.file */
  int line;              /* 1-based line of the element */
  const char *element;   /* static string: element name, e.g. "contact" */
} mbd_loc;

typedef struct mbd_spec_param {
  char *name, *value;      /* value: an expression of earlier or later params */
  char *unit, *desc;       /* optional */
  mbd_loc loc;
} mbd_spec_param;

typedef enum { MBD_JOINT_HINGE = 0, MBD_JOINT_SLIDE } mbd_joint_type;

typedef struct mbd_spec_joint {
  char *name;              /* the generalized coordinate's name */
  mbd_joint_type type;
  char *axis[3];           /* slide: direction in the parent frame ("1 0" or "1, 0");
                              hinge (spatial models only): the rotation axis in
                              the frame before the joint (NULL: 0 0 1); [2] is
                              NULL in a planar model */
  mbd_loc loc;
} mbd_spec_joint;

typedef struct mbd_spec_mass {    /* <inertial> or <mass> (point mass) */
  char *name;              /* optional for <inertial>, defaults to the body's */
  char *mass;
  char *inertia;           /* NULL for a point mass; the attribute's text */
  int n_inertia;           /* spatial <inertial>: 3 (principal moments) or 6
                              (Ixx Iyy Izz Ixy Ixz Iyz, the tensor's entries);
                              planar: 1 (inertia_v[0] is the text too) */
  char *inertia_v[6];      /* the components of inertia */
  char *pos[3];            /* CoM (or point) in the body frame ([2]: spatial) */
  mbd_loc loc;
} mbd_spec_mass;

/* circle: planar rolling circle; stop: joint limit; disc, sphere, point:
 * the spatial feet on the slope plane (spatial models only) */
typedef enum {
  MBD_CONTACT_CIRCLE = 0,
  MBD_CONTACT_STOP,
  MBD_CONTACT_DISC,
  MBD_CONTACT_SPHERE,
  MBD_CONTACT_POINT
} mbd_contact_kind;
/* What a tensile constraint force means: release the contact, end the run
 * (fail), or nothing — a stop that holds both ways, a latch such as a locked
 * knee, released only when its `release` contact leaves the ground (hold). */
typedef enum { MBD_LIFTOFF_RELEASE = 0, MBD_LIFTOFF_FAIL, MBD_LIFTOFF_HOLD } mbd_liftoff;

typedef struct mbd_spec_contact {
  char *name;
  mbd_contact_kind kind;
  int body;                /* index into bodies (the enclosing body) */
  char *center[3];         /* circle: centre in the body frame ([2]: spatial) */
  char *radius;            /* circle, disc, sphere: radius >= 0 (0 = point foot) */
  char *axis[3];           /* disc: its axis in the body frame (unit) */
  char *tube;              /* disc: tube radius >= 0 (NULL: 0, a knife edge) */
  char *joint;             /* stop: name of a hinge/slide coordinate */
  char *min, *max;         /* stop: one of them: gap = q - min or max - q */
  mbd_liftoff liftoff;     /* what a tensile force means (attribute liftoff) */
  int rolling_velocity;    /* circle: rolling="velocity" (no slip imposed on the
                              velocities only; default "position") */
  mbd_loc loc;
  char *release;           /* hold: the contact whose release frees it (NULL: never) */
  char *mu;                /* contact: friction coefficient, an expression of
                              parameters (NULL: none, the contact never slips) */
  int slide;               /* contact: slide="coulomb" (1): over mu it slides with
                              Coulomb friction; 0 (slide="slip", the default): a
                              need over mu ends the run with the outcome slip */
} mbd_spec_contact;

typedef struct mbd_spec_body {
  char *name;
  int parent;              /* index of the parent body, -1 for the world */
  char *pos[3];            /* body frame origin in the parent frame (default 0,0);
                              [2]: spatial models only */
  size_t n_joints;         /* joints in order: applied parent -> body */
  mbd_spec_joint *joints;
  size_t n_masses;         /* <inertial> and <mass> children */
  mbd_spec_mass *masses;
  mbd_loc loc;
} mbd_spec_body;

typedef enum { MBD_FORCE_SPRING = 0, MBD_FORCE_TORQUE } mbd_force_kind;

typedef struct mbd_spec_force {
  char *name;
  mbd_force_kind kind;
  char *body1, *body2;     /* spring: torque acts on the relative angle
                              theta2 - theta1 (body1 NULL = world);
                              torque: body2 is the body acted on */
  char *stiffness, *damping, *rest;   /* spring (NULL = 0) */
  char *value;             /* torque */
  char *axis[3];           /* torque in a spatial model: the axis in body2's
                              frame (NULL: 0 0 1) */
  char *joint;             /* spring: the hinge or slide coordinate it acts on
                              (then body1 and body2 are NULL) */
  mbd_loc loc;
} mbd_spec_force;

typedef struct mbd_spec_guard {   /* a crossing of `contact` counts only if `when` */
  char *contact, *when;
  mbd_loc loc;
} mbd_spec_guard;

typedef struct mbd_spec_fail {    /* terminal outcome `name` when `when` holds */
  char *name, *when;
  mbd_loc loc;
} mbd_spec_fail;

typedef struct mbd_spec_swap {    /* relabelling pair: coordinates or contacts */
  char *a, *b;
  mbd_loc loc;
} mbd_spec_swap;

typedef struct mbd_spec_section {
  char *after;             /* contact whose impact defines the section */
  size_t n_independent;    /* names; a trailing ' means the rate */
  char **independent;
  size_t n_swaps;
  mbd_spec_swap *swaps;
  size_t n_negate;         /* coordinates negated after the swaps (a mirror) */
  char **negate;
  mbd_loc loc;
  char *guess;             /* optional: a starting point for the fixed-point
                              search, expressions separated by commas, one
                              per independent variable */
} mbd_spec_section;

typedef struct mbd_spec_init_coord {
  char *name;
  char *value, *rate;      /* expressions; value may use other coordinates
                              (a starting guess for dependent ones) */
  mbd_loc loc;
} mbd_spec_init_coord;

typedef struct mbd_spec_initial {
  size_t n_active;         /* contacts active (enforced) at t = 0 */
  char **active;
  size_t n_touching;       /* contacts at zero gap but not enforced (section) */
  char **touching;
  size_t n_coords;
  mbd_spec_init_coord *coords;
  mbd_loc loc;
} mbd_spec_initial;

typedef struct mbd_spec {
  char *file;              /* path as given to the loader */
  char *name;              /* model name */
  char *gravity, *slope;   /* world: magnitude, slope angle (rad) */
  int dim;                 /* world dim: 2 (planar, the default) or 3 (spatial):
                              the number of components of every vector */
  mbd_loc world_loc;
  size_t n_params;    mbd_spec_param *params;
  size_t n_bodies;    mbd_spec_body *bodies;      /* parents before children */
  size_t n_contacts;  mbd_spec_contact *contacts;
  size_t n_forces;    mbd_spec_force *forces;
  size_t n_guards;    mbd_spec_guard *guards;
  size_t n_fails;     mbd_spec_fail *fails;
  int has_section;    mbd_spec_section section;
  int has_initial;    mbd_spec_initial initial;
} mbd_spec;

void mbd_spec_free(mbd_spec *s);

/* Override (or add) a parameter's value text, e.g. from --set name=value.
 * MBD_ENAME if no parameter has that name. */
int mbd_spec_set_param(mbd_spec *s, const char *name, const char *value, mbd_err *err);

#endif
