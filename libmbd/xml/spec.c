/* libmbd/xml/spec.c — releasing and editing an mbd_spec.
 *
 * mbd_spec_free must cope with a partly filled spec (the loader frees its
 * work on every error path with it): arrays are zero-initialised, so every
 * absent string is NULL and every absent array has count 0 or NULL entries. */
#include "libmbd/xml/spec.h"

#include <string.h>

#include "libmbd/util/alloc.h"

static void free_list(size_t n, char **v)
{
  size_t i;
  if (!v) return;
  for (i = 0; i < n; i++) mbd_free(v[i]);
  mbd_free(v);
}

static void free_body(mbd_spec_body *b)
{
  size_t i;
  mbd_free(b->name);
  for (i = 0; i < 3; i++) mbd_free(b->pos[i]);
  if (b->joints)
    for (i = 0; i < b->n_joints; i++) {
      mbd_free(b->joints[i].name);
      for (int k = 0; k < 3; k++) mbd_free(b->joints[i].axis[k]);
    }
  mbd_free(b->joints);
  if (b->masses)
    for (i = 0; i < b->n_masses; i++) {
      mbd_spec_mass *m = &b->masses[i];
      mbd_free(m->name);
      mbd_free(m->mass);
      mbd_free(m->inertia);
      for (int k = 0; k < 6; k++) mbd_free(m->inertia_v[k]);
      for (int k = 0; k < 3; k++) mbd_free(m->pos[k]);
    }
  mbd_free(b->masses);
}

void mbd_spec_free(mbd_spec *s)
{
  size_t i;
  if (!s) return;
  if (s->params)
    for (i = 0; i < s->n_params; i++) {
      mbd_free(s->params[i].name);
      mbd_free(s->params[i].value);
      mbd_free(s->params[i].unit);
      mbd_free(s->params[i].desc);
    }
  mbd_free(s->params);
  if (s->bodies)
    for (i = 0; i < s->n_bodies; i++) free_body(&s->bodies[i]);
  mbd_free(s->bodies);
  if (s->contacts)
    for (i = 0; i < s->n_contacts; i++) {
      mbd_spec_contact *c = &s->contacts[i];
      mbd_free(c->name);
      for (int k = 0; k < 3; k++) mbd_free(c->center[k]);
      mbd_free(c->radius);
      for (int k = 0; k < 3; k++) mbd_free(c->axis[k]);
      mbd_free(c->tube);
      mbd_free(c->joint);
      mbd_free(c->min);
      mbd_free(c->max);
      mbd_free(c->release);
      mbd_free(c->mu);
    }
  mbd_free(s->contacts);
  if (s->forces)
    for (i = 0; i < s->n_forces; i++) {
      mbd_spec_force *f = &s->forces[i];
      mbd_free(f->name);
      mbd_free(f->body1);
      mbd_free(f->body2);
      for (int k = 0; k < 3; k++) mbd_free(f->axis[k]);
      mbd_free(f->joint);
      mbd_free(f->stiffness);
      mbd_free(f->damping);
      mbd_free(f->rest);
      mbd_free(f->value);
    }
  mbd_free(s->forces);
  if (s->guards)
    for (i = 0; i < s->n_guards; i++) {
      mbd_free(s->guards[i].contact);
      mbd_free(s->guards[i].when);
    }
  mbd_free(s->guards);
  if (s->fails)
    for (i = 0; i < s->n_fails; i++) {
      mbd_free(s->fails[i].name);
      mbd_free(s->fails[i].when);
    }
  mbd_free(s->fails);
  /* section and initial are freed whether or not has_* was set: the loader
   * may have filled them partly */
  mbd_free(s->section.after);
  mbd_free(s->section.guess);
  free_list(s->section.n_independent, s->section.independent);
  if (s->section.swaps)
    for (i = 0; i < s->section.n_swaps; i++) {
      mbd_free(s->section.swaps[i].a);
      mbd_free(s->section.swaps[i].b);
    }
  mbd_free(s->section.swaps);
  free_list(s->section.n_negate, s->section.negate);
  free_list(s->initial.n_active, s->initial.active);
  free_list(s->initial.n_touching, s->initial.touching);
  if (s->initial.coords)
    for (i = 0; i < s->initial.n_coords; i++) {
      mbd_free(s->initial.coords[i].name);
      mbd_free(s->initial.coords[i].value);
      mbd_free(s->initial.coords[i].rate);
    }
  mbd_free(s->initial.coords);
  mbd_free(s->name);
  mbd_free(s->gravity);
  mbd_free(s->slope);
  mbd_free(s->file);
  mbd_free(s);
}

int mbd_spec_set_param(mbd_spec *s, const char *name, const char *value, mbd_err *err)
{
  size_t i;
  char *v;
  if (!s || !name || !value)
    return mbd_err_set(err, MBD_EINVAL, "mbd_spec_set_param: NULL argument");
  for (i = 0; i < s->n_params; i++)
    if (s->params[i].name && strcmp(s->params[i].name, name) == 0) break;
  if (i == s->n_params) return mbd_err_set(err, MBD_ENAME, "no parameter named '%s'", name);
  /* copy first: on failure the old value stays */
  if (!(v = mbd_strdup(value)))
    return mbd_err_set(err, MBD_ENOMEM, "out of memory setting parameter '%s'", name);
  mbd_free(s->params[i].value);
  s->params[i].value = v;
  return MBD_OK;
}
