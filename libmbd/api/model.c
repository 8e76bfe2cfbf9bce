/* libmbd/api/model.c — the public API (libmbd/mbd.h): versions, loading a
 * model from a file or a string, and its names.  A thin layer: the public
 * mbd_model is the compiled model of libmbd/compile itself (opaque to users);
 * loading is mbd_xml_load / mbd_xml_load_memory, mbd_spec_apply_sets and
 * mbd_compile, as mbd-run does. */
#include "libmbd/api/api.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

const char *mbd_version(void) { return MBD_VERSION; }
int mbd_api_version(void) { return MBD_API_VERSION; }

/* Compile a spec (consumed) with the overrides; the codegen choice of
 * $MBD_CODEGEN (default off: no compiler is run behind the caller's back). */
static mbd_model *finish(mbd_spec *s, size_t n_set, const char *const *set, mbd_err *err)
{
  mbd_model *m = NULL;
  if (!s) return NULL;
  if (n_set > 0 && !set) {
    mbd_err_set(err, MBD_EINVAL, "mbd_model_open: %zu parameter overrides but set is NULL", n_set);
  } else if (mbd_spec_apply_sets(s, n_set, set, err) == MBD_OK) {
    m = mbd_compile(s, err);
  }
  mbd_spec_free(s);
  if (m) {
    mbd_err e;
    memset(&e, 0, sizeof e);
    if (mbd_model_codegen(m, mbd_codegen_mode_env(MBD_CODEGEN_OFF), -1.0, NULL, NULL, &e) != MBD_OK) {
      mbd_err_set(err, e.code, "$MBD_CODEGEN=on: %s", e.msg);
      mbd_model_free(m);
      m = NULL;
    }
  }
  return m;
}

mbd_model *mbd_model_open(const char *path, size_t n_set, const char *const *set, mbd_err *err)
{
  if (!path) {
    mbd_err_set(err, MBD_EINVAL, "mbd_model_open: the file name is NULL");
    return NULL;
  }
  return finish(mbd_xml_load(path, err), n_set, set, err);
}

mbd_model *mbd_model_open_string(const char *xml, size_t len, const char *name, size_t n_set,
                                 const char *const *set, mbd_err *err)
{
  if (!xml) {
    mbd_err_set(err, MBD_EINVAL, "mbd_model_open_string: the XML text is NULL");
    return NULL;
  }
  if (len == 0) len = strlen(xml);
  return finish(mbd_xml_load_memory(xml, len, name ? name : "<string>", err), n_set, set, err);
}

void mbd_model_close(mbd_model *m) { mbd_model_free(m); }

const char *mbd_model_name(const mbd_model *m) { return m ? m->name : NULL; }
int mbd_model_dim(const mbd_model *m) { return m ? m->dim : -1; }

int mbd_model_count(const mbd_model *m, mbd_item kind)
{
  if (!m) return -1;
  switch (kind) {
  case MBD_COORD: return m->nq;
  case MBD_STATE: return 2 * m->nq;
  case MBD_PARAM: return m->np;
  case MBD_CONTACT: return m->nc;
  case MBD_SECTION: return m->section.present ? m->section.n_indep : 0;
  }
  return -1;
}

int mbd_model_section_var(const mbd_model *m, int i)
{
  if (!m || i < 0 || i >= mbd_model_count(m, MBD_SECTION)) return -1;
  return m->section.indep[i];
}

int mbd_model_name_of(const mbd_model *m, mbd_item kind, int i, char *buf, size_t size)
{
  const char *name = NULL, *tick = "";
  int n = mbd_model_count(m, kind);
  if (n < 0 || i < 0 || i >= n || (!buf && size > 0)) return -1;
  if (kind == MBD_SECTION) {
    i = m->section.indep[i];
    kind = MBD_STATE;
  }
  switch (kind) {
  case MBD_COORD: name = m->q_names[i]; break;
  case MBD_STATE:
    name = m->q_names[i % m->nq];
    tick = i >= m->nq ? "'" : "";
    break;
  case MBD_PARAM: name = m->p_names[i]; break;
  case MBD_CONTACT: name = m->contacts[i].name; break;
  case MBD_SECTION: break;
  }
  return snprintf(buf, size, "%s%s", name ? name : "", tick);
}

int mbd_model_index(const mbd_model *m, mbd_item kind, const char *name)
{
  if (!m || !name) return -1;
  switch (kind) {
  case MBD_COORD: return mbd_model_find_q(m, name);
  case MBD_STATE: return mbd_model_find_state(m, name);
  case MBD_PARAM: return mbd_model_find_p(m, name);
  case MBD_CONTACT: return mbd_model_find_contact(m, name);
  case MBD_SECTION: {
    int k = mbd_model_find_state(m, name);
    for (int i = 0; k >= 0 && i < mbd_model_count(m, MBD_SECTION); i++)
      if (m->section.indep[i] == k) return i;
    return -1;
  }
  }
  return -1;
}

double mbd_model_param_default(const mbd_model *m, int i)
{
  if (!m || i < 0 || i >= m->np) return NAN;
  return m->p_default[i];
}

int mbd_api_check_size(const char *fn, const char *what, size_t n, size_t want, mbd_err *err)
{
  if (n != want)
    return mbd_err_set(err, MBD_EINVAL, "%s: %s has %zu values, the model needs %zu", fn, what, n,
                       want);
  return MBD_OK;
}

int mbd_api_option_double(const char *fn, const char *name, const char *value, double *x,
                          mbd_err *err)
{
  char *end = NULL;
  double v;
  if (!value) return mbd_err_set(err, MBD_EINVAL, "%s: option %s: the value is NULL", fn, name);
  v = strtod(value, &end);
  while (end && (*end == ' ' || *end == '\t')) end++;
  if (end == value || !end || *end != '\0' || !isfinite(v))
    return mbd_err_set(err, MBD_EINVAL, "%s: option %s: '%s' is not a finite number", fn, name,
                       value);
  *x = v;
  return MBD_OK;
}

int mbd_api_sim_option(const char *fn, mbd_sim_opts *o, const char *name, const char *value,
                       mbd_err *err)
{
  double x;
  int rc;
  if (!name) return mbd_err_set(err, MBD_EINVAL, "%s: the option name is NULL", fn);
  if (strcmp(name, "method") == 0) {
    if (value && strcmp(value, "rk4") == 0) o->method = MBD_INTEG_RK4;
    else if (value && (strcmp(value, "dopri5") == 0 || strcmp(value, "dopri") == 0))
      o->method = MBD_INTEG_DOPRI5;
    else
      return mbd_err_set(err, MBD_EINVAL, "%s: option method: '%s' is neither rk4 nor dopri5", fn,
                         value ? value : "(null)");
    return MBD_OK;
  }
  if (strcmp(name, "dt") != 0 && strcmp(name, "rtol") != 0 && strcmp(name, "atol") != 0 &&
      strcmp(name, "step_time_max") != 0)
    return 1;   /* not an integrator option */
  if ((rc = mbd_api_option_double(fn, name, value, &x, err)) != MBD_OK) return rc;
  if (!(x > 0.0))
    return mbd_err_set(err, MBD_EINVAL, "%s: option %s: %s is not positive", fn, name, value);
  if (strcmp(name, "dt") == 0) o->dt = x;
  else if (strcmp(name, "rtol") == 0) o->rtol = x;
  else if (strcmp(name, "atol") == 0) o->atol = x;
  else o->step_time_max = x;
  return MBD_OK;
}

int mbd_api_param(const char *fn, const mbd_model *m, double *p, const char *name, double *value,
                  int set, mbd_err *err)
{
  int i;
  if (!name) return mbd_err_set(err, MBD_EINVAL, "%s: the parameter name is NULL", fn);
  if (!value) return mbd_err_set(err, MBD_EINVAL, "%s: the value pointer is NULL", fn);
  if ((i = mbd_model_find_p(m, name)) < 0)
    return mbd_err_set(err, MBD_ENAME, "%s: model %s has no parameter '%s'", fn,
                       m->name ? m->name : "?", name);
  if (set) {
    if (!isfinite(*value))
      return mbd_err_set(err, MBD_ENONFINITE, "%s: parameter %s: the value is not finite", fn,
                         name);
    p[i] = *value;
  } else {
    *value = p[i];
  }
  return MBD_OK;
}
