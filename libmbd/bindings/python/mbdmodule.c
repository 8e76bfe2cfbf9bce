/* libmbd/bindings/python/mbdmodule.c — the Python module `mbd`: libmbd's
 * public C API (libmbd/mbd.h) for Python with NumPy arrays (doc/python.md).
 *
 *   m = mbd.Model("models/compass.xml", gamma=0.02)
 *   fp = m.fixedpoint()          fp.v, fp.eigenvalues, fp.jacobian, fp.stable
 *   tr = m.simulate(steps=10)    tr.t, tr.q, tr.qd, tr.lam, tr.events
 *
 * A Model holds the compiled model, its parameters and options, and a gait
 * analysis (for models with a <section>).  Every long call converts and
 * checks its arguments first (TypeError, ValueError), then runs the library
 * without the GIL; the library polls a cancel hook (mbd_analysis_set_cancel,
 * or the sample callback of a simulation) which, in the thread that made
 * the call, takes the GIL back every 20 ms and runs Python's signal
 * handlers: a KeyboardInterrupt from Ctrl-C stops the call, nothing of its
 * results is kept and the exception propagates.  A Model is used by one
 * call at a time: another thread (or a signal handler) calling into a Model
 * that is busy gets a RuntimeError instead of a data race. */
#define PY_SSIZE_T_CLEAN
#include <Python.h>
#include <structmember.h>
#define NPY_NO_DEPRECATED_API NPY_1_7_API_VERSION
#include <numpy/arrayobject.h>

#include <math.h>
#include <pthread.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "libmbd/mbd.h"

static PyObject *Error;   /* mbd.Error */

/* Raise mbd.Error(msg) with .code (an MBD_E* value) and .strerror. */
static PyObject *raise_mbd(const mbd_err *err, int rc)
{
  int code = err->code ? err->code : rc;
  const char *msg = err->msg[0] ? err->msg : mbd_strerror(code);
  PyObject *exc = PyObject_CallFunction(Error, "s", msg);
  if (!exc) return NULL;
  PyObject *c = PyLong_FromLong(code), *s = PyUnicode_FromString(mbd_strerror(code));
  if (c && s && PyObject_SetAttrString(exc, "code", c) == 0 &&
      PyObject_SetAttrString(exc, "strerror", s) == 0)
    PyErr_SetObject(Error, exc);
  Py_XDECREF(c);
  Py_XDECREF(s);
  Py_DECREF(exc);
  return NULL;
}

/* ---- a call without the GIL that Ctrl-C can stop ---- */

typedef struct call {
  PyThreadState *ts;        /* the caller's, saved while the library runs */
  pthread_t self;           /* the caller's thread: only it runs Python */
  struct timespec last;     /* the last look at the signals */
  int active;               /* between call_begin and call_end (else the hook is inert) */
  volatile sig_atomic_t stop;   /* a Python exception is pending: stop */
} call;

static void call_begin(call *c)
{
  c->self = pthread_self();
  c->stop = 0;
  clock_gettime(CLOCK_MONOTONIC, &c->last);
  c->active = 1;
  c->ts = PyEval_SaveThread();
}

static void call_end(call *c)
{
  PyEval_RestoreThread(c->ts);
  c->active = 0;
}

/* The cancel hook: non-zero once Python's signal handlers raised. */
static int call_poll(void *ctx)
{
  call *c = ctx;
  struct timespec now;
  if (c->stop) return 1;
  /* a worker thread of a sweep or basin, or (never) a run outside a call */
  if (!c->active || !pthread_equal(pthread_self(), c->self)) return 0;
  clock_gettime(CLOCK_MONOTONIC, &now);
  if ((now.tv_sec - c->last.tv_sec) * 1000000000L + (now.tv_nsec - c->last.tv_nsec) < 20000000L)
    return 0;
  c->last = now;
  PyEval_RestoreThread(c->ts);
  if (PyErr_CheckSignals() < 0) c->stop = 1;
  c->ts = PyEval_SaveThread();
  return c->stop != 0;
}

/* ---- argument conversion ---- */

/* A float64 1-D array of n values from a sequence (TypeError for text and
 * for what does not convert safely, ValueError for another length). */
static PyArrayObject *vector(PyObject *o, npy_intp n, const char *what)
{
  PyArrayObject *a;
  if (o == NULL || o == Py_None || PyUnicode_Check(o) || PyBytes_Check(o)) {
    PyErr_Format(PyExc_TypeError, "%s must be a sequence of %zd numbers", what, (Py_ssize_t)n);
    return NULL;
  }
  a = (PyArrayObject *)PyArray_FromAny(o, PyArray_DescrFromType(NPY_DOUBLE), 0, 0,
                                       NPY_ARRAY_CARRAY_RO, NULL);
  if (!a) {
    if (PyErr_ExceptionMatches(PyExc_ValueError) || PyErr_ExceptionMatches(PyExc_TypeError)) {
      PyErr_Clear();
      PyErr_Format(PyExc_TypeError, "%s must be a sequence of %zd numbers", what, (Py_ssize_t)n);
    }
    return NULL;
  }
  if (PyArray_NDIM(a) == 0) {   /* a number, not a sequence */
    Py_DECREF(a);
    PyErr_Format(PyExc_TypeError, "%s must be a sequence of %zd numbers, not %s", what, (Py_ssize_t)n,
                 Py_TYPE(o)->tp_name);
    return NULL;
  }
  if (PyArray_NDIM(a) != 1 || PyArray_DIM(a, 0) != n) {
    PyErr_Format(PyExc_ValueError, "%s must have shape (%zd,), not %s%zd values%s", what,
                 (Py_ssize_t)n, PyArray_NDIM(a) == 1 ? "" : "an array of ",
                 (Py_ssize_t)PyArray_SIZE(a), PyArray_NDIM(a) == 1 ? "" : " in more than one axis");
    if (PyArray_NDIM(a) != 1) {
      PyErr_Clear();
      PyErr_Format(PyExc_ValueError, "%s must have shape (%zd,), not a %d-dimensional array", what,
                   (Py_ssize_t)n, PyArray_NDIM(a));
    }
    Py_DECREF(a);
    return NULL;
  }
  return a;
}

/* A number (int or float, not bool) into *x; TypeError otherwise. */
static int number(PyObject *o, const char *what, double *x)
{
  if (!o || PyBool_Check(o) || !(PyFloat_Check(o) || PyLong_Check(o) || PyArray_IsScalar(o, Number))) {
    PyErr_Format(PyExc_TypeError, "%s must be a number, not %s", what, o ? Py_TYPE(o)->tp_name : "None");
    return -1;
  }
  *x = PyFloat_AsDouble(o);
  return *x == -1.0 && PyErr_Occurred() ? -1 : 0;
}

static PyObject *vec_out(const double *x, npy_intp n)
{
  PyObject *a = PyArray_SimpleNew(1, &n, NPY_DOUBLE);
  if (a) memcpy(PyArray_DATA((PyArrayObject *)a), x, (size_t)n * sizeof *x);
  return a;
}

/* n × n from a column-major J: a[i, j] = J[i + j n] = ∂S_i/∂v_j */
static PyObject *mat_out(const double *J, npy_intp n)
{
  npy_intp dims[2] = {n, n};
  PyObject *a = PyArray_SimpleNew(2, dims, NPY_DOUBLE);
  if (!a) return NULL;
  double *p = PyArray_DATA((PyArrayObject *)a);
  for (npy_intp i = 0; i < n; i++)
    for (npy_intp j = 0; j < n; j++) p[i * n + j] = J[i + j * n];
  return a;
}

static PyObject *eig_out(const double *re, const double *im, npy_intp n)
{
  PyObject *a = PyArray_SimpleNew(1, &n, NPY_COMPLEX128);
  if (!a) return NULL;
  npy_cdouble *p = PyArray_DATA((PyArrayObject *)a);
  for (npy_intp i = 0; i < n; i++) {
    p[i].real = re[i];
    p[i].imag = im[i];
  }
  return a;
}

/* ---- result types (struct sequences: attributes, and tuples to unpack) ---- */

static PyStructSequence_Field fp_fields[] = {
  {"v", "the section point (ndarray, nv)"},
  {"eigenvalues", "eigenvalues of the Jacobian (complex ndarray, nv), as LAPACK orders them"},
  {"jacobian", "J[i, j] = dS_i/dv_j at v (ndarray, nv x nv)"},
  {"stable", "every |eigenvalue| < 1 (and v is a fixed point)"},
  {"step_period", "time of the step from v (s)"},
  {"step_length", "distance between the footholds of that step"},
  {"converged", "Newton converged (stability(): True)"},
  {"fixed", "|S(v) - v| <= fp_tol: the eigenvalues are a verdict"},
  {"iterations", "Newton updates made"},
  {"residual", "|S(v) - v|"},
  {"max_abs", "spectral radius of the Jacobian"},
  {NULL, NULL}};
static PyStructSequence_Desc fp_desc = {
  "mbd.FixedPoint",
  "A fixed point of the step map and its stability (Model.fixedpoint, Model.stability).",
  fp_fields, 11};
static PyTypeObject FixedPointType;

static PyStructSequence_Field step_fields[] = {
  {"v", "S(v) (ndarray, nv), or None when the step does not complete"},
  {"outcome", "how the step ended: 'completed', 'fail', 'lost-contact', 'stopped', 'timeout', ..."},
  {"period", "time of the step (s)"},
  {"length", "distance between the footholds"},
  {NULL, NULL}};
static PyStructSequence_Desc step_desc = {
  "mbd.Step", "One application of the step map (Model.step_map): v, outcome, period, length.",
  step_fields, 4};
static PyTypeObject StepType;

static PyStructSequence_Field event_fields[] = {
  {"kind", "'impact-before', 'impact-after', 'liftoff', 'fail' or 'slip'"},
  {"t", "time (s)"},
  {"contact", "the contact struck or released (a name; for 'fail' the fail condition's index)"},
  {"index", "the sample of the trajectory at the event (tr.t[index] == t)"},
  {NULL, NULL}};
static PyStructSequence_Desc event_desc = {
  "mbd.Event", "An event of a simulation (Trajectory.events): kind, t, contact, index.",
  event_fields, 4};
static PyTypeObject EventType;

static PyStructSequence_Field traj_fields[] = {
  {"t", "sample times (ndarray, n)"},
  {"q", "coordinates (ndarray, n x nq; columns: Model.coordinates)"},
  {"qd", "rates (ndarray, n x nq)"},
  {"lam", "contact forces (ndarray, n x ncomp: per enforced contact its normal force first)"},
  {"events", "list of mbd.Event"},
  {"outcome", "how the run ended: 'completed', 'fail', 'lost-contact', 'stopped', 'timeout', ..."},
  {"steps", "foot impacts"},
  {NULL, NULL}};
static PyStructSequence_Desc traj_desc = {
  "mbd.Trajectory",
  "A simulation (Model.simulate): arrays t, q, qd, lam, the events, outcome and steps.",
  traj_fields, 7};
static PyTypeObject TrajectoryType;

static PyStructSequence_Field sweep_fields[] = {
  {"param", "the parameter values (ndarray, n)"},
  {"ok", "a fixed point was found (bool ndarray, n)"},
  {"v", "the fixed points (ndarray, n x nv; NaN where not ok)"},
  {"eigenvalues", "their eigenvalues (complex ndarray, n x nv)"},
  {"stable", "stable (bool ndarray, n)"},
  {NULL, NULL}};
static PyStructSequence_Desc sweep_desc = {
  "mbd.Sweep", "The fixed point followed along a parameter (Model.sweep).", sweep_fields, 5};
static PyTypeObject SweepType;

/* ---- Model ---- */

typedef struct ModelObject {
  PyObject_HEAD
  mbd_model *m;
  mbd_analysis *a;         /* NULL without a <section> (a_err says why) */
  mbd_err a_err;
  int np, nq, nv, nc;
  double *p;               /* the parameters (Model.params) */
  PyObject *state_opts;    /* dict: the integrator options new states get */
  int busy;                /* a call is running (its GIL released) */
  call c;                  /* the running call: the analysis' cancel hook polls it */
} ModelObject;

static PyTypeObject ModelType;
static PyTypeObject ParamsType;

static int busy_enter(ModelObject *self)
{
  if (self->busy) {
    PyErr_SetString(PyExc_RuntimeError, "this mbd.Model is busy with another call (a Model is used by "
                    "one thread at a time)");
    return -1;
  }
  self->busy = 1;
  return 0;
}

static PyObject *name_of(const mbd_model *m, mbd_item kind, int i)
{
  char buf[256];
  int n = mbd_model_name_of(m, kind, i, buf, sizeof buf);
  if (n < 0) return PyErr_Format(PyExc_IndexError, "no item %d", i);
  if ((size_t)n < sizeof buf) return PyUnicode_FromString(buf);
  char *big = malloc((size_t)n + 1);
  if (!big) return PyErr_NoMemory();
  mbd_model_name_of(m, kind, i, big, (size_t)n + 1);
  PyObject *s = PyUnicode_FromString(big);
  free(big);
  return s;
}

static PyObject *names(const mbd_model *m, mbd_item kind)
{
  int n = mbd_model_count(m, kind);
  PyObject *t = PyTuple_New(n < 0 ? 0 : n);
  for (int i = 0; t && i < n; i++) {
    PyObject *s = name_of(m, kind, i);
    if (!s) {
      Py_DECREF(t);
      return NULL;
    }
    PyTuple_SET_ITEM(t, i, s);
  }
  return t;
}

/* "name=value" overrides from keyword arguments (numbers or expressions). */
static int overrides(PyObject *kw, char ***set, Py_ssize_t *n)
{
  PyObject *k, *v;
  Py_ssize_t pos = 0, i = 0;
  *set = NULL;
  *n = kw ? PyDict_Size(kw) : 0;
  if (*n == 0) return 0;
  if (!(*set = calloc((size_t)*n, sizeof **set))) {
    PyErr_NoMemory();
    return -1;
  }
  while (PyDict_Next(kw, &pos, &k, &v)) {
    const char *name = PyUnicode_AsUTF8(k), *val = NULL;
    char num[64];
    double x;
    if (!name) return -1;
    if (PyUnicode_Check(v)) {
      if (!(val = PyUnicode_AsUTF8(v))) return -1;
    } else {
      if (number(v, name, &x) < 0) {
        PyErr_Format(PyExc_TypeError, "parameter %s must be a number or an expression (str), not %s",
                     name, Py_TYPE(v)->tp_name);
        return -1;
      }
      snprintf(num, sizeof num, "%.17g", x);
      val = num;
    }
    size_t len = strlen(name) + strlen(val) + 2;
    if (!((*set)[i] = malloc(len))) {
      PyErr_NoMemory();
      return -1;
    }
    snprintf((*set)[i++], len, "%s=%s", name, val);
  }
  return 0;
}

static void free_set(char **set, Py_ssize_t n)
{
  for (Py_ssize_t i = 0; set && i < n; i++) free(set[i]);
  free(set);
}

/* The Model around a freshly loaded model (or NULL with the error raised). */
static PyObject *model_wrap(PyTypeObject *type, mbd_model *m, const mbd_err *err, int rc)
{
  ModelObject *self;
  if (!m) return raise_mbd(err, rc);
  if (!(self = (ModelObject *)type->tp_alloc(type, 0))) {
    mbd_model_close(m);
    return NULL;
  }
  self->m = m;
  self->np = mbd_model_count(m, MBD_PARAM);
  self->nq = mbd_model_count(m, MBD_COORD);
  self->nv = mbd_model_count(m, MBD_SECTION);
  self->nc = mbd_model_count(m, MBD_CONTACT);
  if (!(self->p = calloc((size_t)self->np + 1, sizeof *self->p)) || !(self->state_opts = PyDict_New())) {
    Py_DECREF(self);
    return PyErr_NoMemory();
  }
  for (int i = 0; i < self->np; i++) self->p[i] = mbd_model_param_default(m, i);
  memset(&self->a_err, 0, sizeof self->a_err);
  self->a = mbd_analysis_new(m, &self->a_err);   /* NULL without a section: fine until used */
  if (self->a && mbd_analysis_set_cancel(self->a, call_poll, &self->c, &self->a_err) != MBD_OK) {
    mbd_analysis_free(self->a);
    self->a = NULL;
  }
  return (PyObject *)self;
}

static PyObject *Model_new(PyTypeObject *type, PyObject *args, PyObject *kw)
{
  PyObject *path;
  char **set;
  Py_ssize_t n;
  mbd_err err = {0};
  mbd_model *m;
  if (!PyArg_ParseTuple(args, "O&:Model", PyUnicode_FSConverter, &path)) return NULL;
  if (overrides(kw, &set, &n) < 0) {
    free_set(set, n);
    Py_DECREF(path);
    return NULL;
  }
  Py_BEGIN_ALLOW_THREADS
  m = mbd_model_open(PyBytes_AS_STRING(path), (size_t)n, (const char *const *)set, &err);
  Py_END_ALLOW_THREADS
  free_set(set, n);
  Py_DECREF(path);
  return model_wrap(type, m, &err, MBD_EIO);
}

PyDoc_STRVAR(from_string_doc,
"Model.from_string(xml, name='<string>', **params) -> Model\n\n"
"A model from its XML text (doc/model-format.md); `name` stands for the file\n"
"name in error messages.  Keyword arguments override parameters as for Model().");

static PyObject *Model_from_string(PyObject *cls, PyObject *args, PyObject *kw)
{
  const char *xml, *name = "<string>";
  Py_ssize_t len, n;
  char **set;
  mbd_err err = {0};
  mbd_model *m;
  PyObject *kwc = NULL;
  if (!PyArg_ParseTuple(args, "s#:from_string", &xml, &len)) return NULL;
  if (kw && PyDict_GetItemString(kw, "name")) {
    PyObject *nm = PyDict_GetItemString(kw, "name");
    if (!PyUnicode_Check(nm)) return PyErr_Format(PyExc_TypeError, "name must be a str");
    name = PyUnicode_AsUTF8(nm);
    if (!(kwc = PyDict_Copy(kw))) return NULL;
    PyDict_DelItemString(kwc, "name");
    kw = kwc;
  }
  if (len == 0) {
    Py_XDECREF(kwc);
    return PyErr_Format(PyExc_ValueError, "from_string: the XML text is empty");
  }
  if (overrides(kw, &set, &n) < 0) {
    free_set(set, n);
    Py_XDECREF(kwc);
    return NULL;
  }
  Py_BEGIN_ALLOW_THREADS
  m = mbd_model_open_string(xml, (size_t)len, name, (size_t)n, (const char *const *)set, &err);
  Py_END_ALLOW_THREADS
  free_set(set, n);
  PyObject *r = model_wrap((PyTypeObject *)cls, m, &err, MBD_EXML);
  Py_XDECREF(kwc);
  return r;
}

static void Model_dealloc(ModelObject *self)
{
  mbd_analysis_free(self->a);
  mbd_model_close(self->m);
  free(self->p);
  Py_XDECREF(self->state_opts);
  Py_TYPE(self)->tp_free((PyObject *)self);
}

/* The analysis with the Model's parameters, or NULL with mbd.Error. */
static mbd_analysis *analysis(ModelObject *self)
{
  mbd_err err = {0};
  char buf[256];
  if (!self->a) {
    raise_mbd(&self->a_err, MBD_EMODEL);
    return NULL;
  }
  for (int i = 0; i < self->np; i++) {
    mbd_model_name_of(self->m, MBD_PARAM, i, buf, sizeof buf);
    if (mbd_analysis_set_param(self->a, buf, self->p[i], &err) != MBD_OK) {
      raise_mbd(&err, MBD_EINVAL);
      return NULL;
    }
  }
  return self->a;
}

static PyObject *Model_get_name(ModelObject *self, void *c)
{
  (void)c;
  return PyUnicode_FromString(mbd_model_name(self->m));
}
static PyObject *Model_get_dim(ModelObject *self, void *c)
{
  (void)c;
  return PyLong_FromLong(mbd_model_dim(self->m));
}
static PyObject *Model_get_items(ModelObject *self, void *c)
{
  return names(self->m, (mbd_item)(intptr_t)c);
}

/* ---- Model.params: a live mapping of the parameters ---- */

typedef struct ParamsObject {
  PyObject_HEAD
  ModelObject *model;
} ParamsObject;

static int param_index(ModelObject *mo, PyObject *key)
{
  const char *name;
  int i;
  if (!PyUnicode_Check(key)) {
    PyErr_Format(PyExc_TypeError, "parameter names are str, not %s", Py_TYPE(key)->tp_name);
    return -1;
  }
  if (!(name = PyUnicode_AsUTF8(key))) return -1;
  if ((i = mbd_model_index(mo->m, MBD_PARAM, name)) < 0)
    PyErr_Format(PyExc_KeyError, "model %s has no parameter '%s'", mbd_model_name(mo->m), name);
  return i;
}

static Py_ssize_t Params_len(ParamsObject *self) { return self->model->np; }

static PyObject *Params_get(ParamsObject *self, PyObject *key)
{
  int i = param_index(self->model, key);
  return i < 0 ? NULL : PyFloat_FromDouble(self->model->p[i]);
}

static int Params_set(ParamsObject *self, PyObject *key, PyObject *val)
{
  double x;
  int i = param_index(self->model, key);
  if (i < 0) return -1;
  if (!val) {
    PyErr_SetString(PyExc_TypeError, "a model's parameters cannot be deleted");
    return -1;
  }
  if (number(val, PyUnicode_AsUTF8(key), &x) < 0) return -1;
  if (!isfinite(x)) {
    PyErr_Format(PyExc_ValueError, "parameter %s must be finite, not %g", PyUnicode_AsUTF8(key), x);
    return -1;
  }
  if (busy_enter(self->model) < 0) return -1;
  self->model->p[i] = x;
  self->model->busy = 0;
  return 0;
}

static int Params_contains(ParamsObject *self, PyObject *key)
{
  if (!PyUnicode_Check(key)) return 0;
  const char *name = PyUnicode_AsUTF8(key);
  return name && mbd_model_index(self->model->m, MBD_PARAM, name) >= 0;
}

static PyObject *Params_keys(ParamsObject *self, PyObject *unused)
{
  (void)unused;
  return names(self->model->m, MBD_PARAM);
}

static PyObject *Params_values(ParamsObject *self, PyObject *unused)
{
  (void)unused;
  return vec_out(self->model->p, self->model->np);
}

static PyObject *Params_items(ParamsObject *self, PyObject *unused)
{
  PyObject *k = Params_keys(self, unused), *l;
  if (!k) return NULL;
  l = PyList_New(self->model->np);
  for (int i = 0; l && i < self->model->np; i++) {
    PyObject *t = Py_BuildValue("(Od)", PyTuple_GET_ITEM(k, i), self->model->p[i]);
    if (!t) {
      Py_CLEAR(l);
      break;
    }
    PyList_SET_ITEM(l, i, t);
  }
  Py_DECREF(k);
  return l;
}

static PyObject *Params_iter(ParamsObject *self)
{
  PyObject *k = Params_keys(self, NULL), *it;
  if (!k) return NULL;
  it = PyObject_GetIter(k);
  Py_DECREF(k);
  return it;
}

static PyObject *Params_getdefault(ParamsObject *self, PyObject *args)
{
  PyObject *key, *dflt = Py_None;
  if (!PyArg_ParseTuple(args, "O|O:get", &key, &dflt)) return NULL;
  if (!Params_contains(self, key)) return Py_NewRef(dflt);
  return Params_get(self, key);
}

static PyObject *Params_repr(ParamsObject *self)
{
  PyObject *items = Params_items(self, NULL), *d, *r;
  if (!items) return NULL;
  d = PyDict_New();
  for (Py_ssize_t i = 0; d && i < PyList_GET_SIZE(items); i++) {
    PyObject *t = PyList_GET_ITEM(items, i);
    PyDict_SetItem(d, PyTuple_GET_ITEM(t, 0), PyTuple_GET_ITEM(t, 1));
  }
  Py_DECREF(items);
  if (!d) return NULL;
  r = PyUnicode_FromFormat("mbd.Params(%R)", d);
  Py_DECREF(d);
  return r;
}

static void Params_dealloc(ParamsObject *self)
{
  Py_XDECREF(self->model);
  Py_TYPE(self)->tp_free((PyObject *)self);
}

static PyMappingMethods Params_as_mapping = {(lenfunc)Params_len, (binaryfunc)Params_get,
                                             (objobjargproc)Params_set};
static PySequenceMethods Params_as_sequence = {.sq_contains = (objobjproc)Params_contains};
static PyMethodDef Params_methods[] = {
  {"keys", (PyCFunction)Params_keys, METH_NOARGS, "The parameter names (tuple, the model's order)."},
  {"values", (PyCFunction)Params_values, METH_NOARGS, "The values (ndarray, in the order of keys())."},
  {"items", (PyCFunction)Params_items, METH_NOARGS, "(name, value) pairs."},
  {"get", (PyCFunction)Params_getdefault, METH_VARARGS, "get(name, default=None)"},
  {NULL, NULL, 0, NULL}};

static PyTypeObject ParamsType = {
  PyVarObject_HEAD_INIT(NULL, 0)
  .tp_name = "mbd.Params",
  .tp_basicsize = sizeof(ParamsObject),
  .tp_dealloc = (destructor)Params_dealloc,
  .tp_repr = (reprfunc)Params_repr,
  .tp_as_mapping = &Params_as_mapping,
  .tp_as_sequence = &Params_as_sequence,
  .tp_iter = (getiterfunc)Params_iter,
  .tp_methods = Params_methods,
  .tp_flags = Py_TPFLAGS_DEFAULT,
  .tp_doc = "The parameters of a Model by name, live: m.params['gamma'] = 0.02 changes the\n"
            "slope for every following call (a parameter change never recompiles).  Unknown\n"
            "names raise KeyError, values that are not finite numbers TypeError/ValueError.",
};

static PyObject *Model_get_params(ModelObject *self, void *c)
{
  (void)c;
  ParamsObject *p = PyObject_New(ParamsObject, &ParamsType);
  if (!p) return NULL;
  Py_INCREF(self);
  p->model = self;
  return (PyObject *)p;
}

/* m.params = {...}: set the names given (the others keep their values) */
static int Model_set_params(ModelObject *self, PyObject *val, void *c)
{
  PyObject *items, *p;
  (void)c;
  if (!val || !PyMapping_Check(val) || PyUnicode_Check(val)) {
    PyErr_SetString(PyExc_TypeError, "params: assign a mapping of names to numbers");
    return -1;
  }
  if (!(items = PyMapping_Items(val))) return -1;
  if (!(p = Model_get_params(self, NULL))) {
    Py_DECREF(items);
    return -1;
  }
  /* check every name and value first: all or nothing */
  double *save = malloc(((size_t)self->np + 1) * sizeof *save);
  int rc = save ? 0 : -1;
  if (save) memcpy(save, self->p, (size_t)self->np * sizeof *save);
  for (Py_ssize_t i = 0; rc == 0 && i < PyList_GET_SIZE(items); i++) {
    PyObject *t = PyList_GET_ITEM(items, i);
    rc = Params_set((ParamsObject *)p, PyTuple_GET_ITEM(t, 0), PyTuple_GET_ITEM(t, 1));
  }
  if (rc < 0 && save) memcpy(self->p, save, (size_t)self->np * sizeof *save);
  if (!save) PyErr_NoMemory();
  free(save);
  Py_DECREF(p);
  Py_DECREF(items);
  return rc;
}

/* ---- options ---- */

static const char *const sim_options[] = {"method", "dt", "rtol", "atol", "step_time_max", NULL};

static int is_sim_option(const char *name)
{
  for (int i = 0; sim_options[i]; i++)
    if (strcmp(name, sim_options[i]) == 0) return 1;
  return 0;
}

PyDoc_STRVAR(set_option_doc,
"set_option(name, value)\n\n"
"An option of the integrator and the analysis (doc/api.md):\n"
"  method 'rk4' (default) or 'dopri5', dt (1e-3), rtol, atol (1e-10),\n"
"  step_time_max (10 s without an impact: outcome 'timeout') -- for every\n"
"  call, simulate() too; and for the analyses: map_steps (1), jacobian\n"
"  ('exact', 'forward', 'central'), fd_step, max_iter (30), tol (1e-12),\n"
"  fp_tol (1e-8), threads (sweep and basin; 0: OpenMP's default).\n"
"value: a number or its text.  Unknown names and bad values raise mbd.Error.");

static PyObject *Model_set_option(ModelObject *self, PyObject *args)
{
  const char *name;
  PyObject *val, *text;
  mbd_err err = {0};
  int rc = MBD_OK;
  if (!PyArg_ParseTuple(args, "sO:set_option", &name, &val)) return NULL;
  if (PyUnicode_Check(val)) {
    text = Py_NewRef(val);
  } else {
    double x;
    if (number(val, name, &x) < 0) return NULL;
    text = PyUnicode_FromFormat("%S", val);
    if (!text) return NULL;
  }
  const char *value = PyUnicode_AsUTF8(text);
  if (!value || busy_enter(self) < 0) {
    Py_DECREF(text);
    return NULL;
  }
  if (self->a) {
    rc = mbd_analysis_set_option(self->a, name, value, &err);
  } else if (is_sim_option(name)) {   /* no analysis: check it on a state */
    mbd_state *s = mbd_state_new(self->m, &err);
    rc = s ? mbd_state_set_option(s, name, value, &err) : err.code;
    mbd_state_free(s);
  } else {
    rc = err.code = MBD_ENAME;
    snprintf(err.msg, sizeof err.msg, "set_option: model %s has no <section>: no analysis option '%s' "
             "(it has method, dt, rtol, atol, step_time_max)", mbd_model_name(self->m), name);
  }
  self->busy = 0;
  if (rc == MBD_OK && is_sim_option(name) && PyDict_SetItemString(self->state_opts, name, text) < 0)
    rc = MBD_ENOMEM;
  Py_DECREF(text);
  if (rc == MBD_ENOMEM && PyErr_Occurred()) return NULL;
  if (rc != MBD_OK) return raise_mbd(&err, rc);
  Py_RETURN_NONE;
}

/* ---- the analyses ---- */

/* The end of a call that ran without the GIL: the exception a signal
 * handler raised, mbd.Error for a library error, else 0. */
static int call_result(ModelObject *self, int rc, const mbd_err *err)
{
  self->busy = 0;
  if (self->c.stop) return -1;   /* KeyboardInterrupt (or what the handler raised) */
  if (rc < 0) {
    raise_mbd(err, rc);
    return -1;
  }
  return 0;
}

/* busy, the parameters in the analysis; NULL with an exception */
static mbd_analysis *analysis_enter(ModelObject *self)
{
  mbd_analysis *a;
  if (busy_enter(self) < 0) return NULL;
  if (!(a = analysis(self))) self->busy = 0;
  return a;
}

static PyObject *fp_result(const double *v, npy_intp n, const double *J, const double *re,
                           const double *im, const mbd_fixedpoint_info *fi)
{
  PyObject *r = PyStructSequence_New(&FixedPointType);
  if (!r) return NULL;
  PyObject *items[11] = {vec_out(v, n), eig_out(re, im, n), mat_out(J, n), PyBool_FromLong(fi->stable && fi->fixed),
                         PyFloat_FromDouble(fi->period), PyFloat_FromDouble(fi->length),
                         PyBool_FromLong(fi->converged), PyBool_FromLong(fi->fixed),
                         PyLong_FromLong(fi->iterations), PyFloat_FromDouble(fi->residual),
                         PyFloat_FromDouble(fi->max_abs)};
  for (int i = 0; i < 11; i++) {
    if (!items[i]) {
      for (int k = i + 1; k < 11; k++) Py_XDECREF(items[k]);
      Py_DECREF(r);
      return NULL;
    }
    PyStructSequence_SET_ITEM(r, i, items[i]);
  }
  return r;
}

PyDoc_STRVAR(fixedpoint_doc,
"fixedpoint(guess=None) -> mbd.FixedPoint\n\n"
"Newton-Raphson on the step map (the paper's eq 10) from guess (nv values,\n"
"Model.section order; default: the model's own section point, initial()).\n"
"Returns v, eigenvalues (complex), jacobian, stable, step_period, step_length,\n"
"converged, fixed, iterations, residual, max_abs.  mbd.Error when Newton cannot\n"
"go on (the message says why).  Ctrl-C raises KeyboardInterrupt.");

static PyObject *Model_fixedpoint(ModelObject *self, PyObject *args, PyObject *kw)
{
  static char *kwlist[] = {"guess", NULL};
  PyObject *go = Py_None;
  PyArrayObject *g = NULL;
  double v[16], J[256], re[16], im[16];
  mbd_fixedpoint_info fi;
  mbd_err err = {0};
  mbd_analysis *a;
  int rc;
  if (!PyArg_ParseTupleAndKeywords(args, kw, "|O:fixedpoint", kwlist, &go)) return NULL;
  if (go != Py_None && !(g = vector(go, self->nv, "guess"))) return NULL;
  if (!(a = analysis_enter(self))) {
    Py_XDECREF(g);
    return NULL;
  }
  if (g) memcpy(v, PyArray_DATA(g), (size_t)self->nv * sizeof *v);
  Py_XDECREF(g);
  call_begin(&self->c);
  rc = g ? MBD_OK : mbd_analysis_initial(a, v, (size_t)self->nv, &err);
  if (rc == MBD_OK) rc = mbd_analysis_fixedpoint(a, v, (size_t)self->nv, J, re, im, &fi, &err);
  call_end(&self->c);
  if (call_result(self, rc, &err) < 0) return NULL;
  return fp_result(v, self->nv, J, re, im, &fi);
}

PyDoc_STRVAR(stability_doc,
"stability(v) -> mbd.FixedPoint\n\n"
"The Jacobian of the step map at v, its eigenvalues and the verdict, without\n"
"iterating (.fixed says whether v is a fixed point; .stable needs it).");

static PyObject *Model_stability(ModelObject *self, PyObject *args, PyObject *kw)
{
  static char *kwlist[] = {"v", NULL};
  PyObject *vo;
  PyArrayObject *va;
  double v[16], J[256], re[16], im[16];
  mbd_fixedpoint_info fi;
  mbd_err err = {0};
  mbd_analysis *a;
  int rc;
  if (!PyArg_ParseTupleAndKeywords(args, kw, "O:stability", kwlist, &vo)) return NULL;
  if (!(va = vector(vo, self->nv, "v"))) return NULL;
  memcpy(v, PyArray_DATA(va), (size_t)self->nv * sizeof *v);
  Py_DECREF(va);
  if (!(a = analysis_enter(self))) return NULL;
  call_begin(&self->c);
  rc = mbd_analysis_stability(a, v, (size_t)self->nv, J, re, im, &fi, &err);
  call_end(&self->c);
  if (call_result(self, rc, &err) < 0) return NULL;
  return fp_result(v, self->nv, J, re, im, &fi);
}

PyDoc_STRVAR(step_map_doc,
"step_map(v) -> mbd.Step\n\n"
"One step from the section point v: (v, outcome, period, length), v = S(v) as\n"
"an ndarray when outcome is 'completed', else None (the walker fell: no error).");

static PyObject *Model_step_map(ModelObject *self, PyObject *args, PyObject *kw)
{
  static char *kwlist[] = {"v", NULL};
  PyObject *vo, *r;
  PyArrayObject *va;
  double v[16], sv[16];
  mbd_step_result sr;
  mbd_err err = {0};
  mbd_analysis *a;
  int rc;
  if (!PyArg_ParseTupleAndKeywords(args, kw, "O:step_map", kwlist, &vo)) return NULL;
  if (!(va = vector(vo, self->nv, "v"))) return NULL;
  memcpy(v, PyArray_DATA(va), (size_t)self->nv * sizeof *v);
  Py_DECREF(va);
  if (!(a = analysis_enter(self))) return NULL;
  call_begin(&self->c);
  rc = mbd_analysis_step_map(a, v, sv, (size_t)self->nv, &sr, &err);
  call_end(&self->c);
  if (call_result(self, rc, &err) < 0) return NULL;
  if (!(r = PyStructSequence_New(&StepType))) return NULL;
  PyObject *x = sr.outcome == MBD_RUN_COMPLETED ? vec_out(sv, self->nv) : Py_NewRef(Py_None);
  PyObject *o = PyUnicode_FromString(mbd_run_outcome_name(sr.outcome));
  PyObject *pe = PyFloat_FromDouble(sr.period), *le = PyFloat_FromDouble(sr.length);
  if (!x || !o || !pe || !le) {
    Py_XDECREF(x), Py_XDECREF(o), Py_XDECREF(pe), Py_XDECREF(le);
    Py_DECREF(r);
    return NULL;
  }
  PyStructSequence_SET_ITEM(r, 0, x);
  PyStructSequence_SET_ITEM(r, 1, o);
  PyStructSequence_SET_ITEM(r, 2, pe);
  PyStructSequence_SET_ITEM(r, 3, le);
  return r;
}

PyDoc_STRVAR(jacobian_doc,
"jacobian(v) -> ndarray (nv x nv)\n\n"
"J[i, j] = dS_i/dv_j at v, by the method of the option 'jacobian' (default\n"
"exact).  mbd.Error when the step from v (or a perturbed one) does not complete.");

static PyObject *Model_jacobian(ModelObject *self, PyObject *args, PyObject *kw)
{
  static char *kwlist[] = {"v", NULL};
  PyObject *vo;
  PyArrayObject *va;
  double v[16], J[256];
  mbd_err err = {0};
  mbd_analysis *a;
  int rc;
  if (!PyArg_ParseTupleAndKeywords(args, kw, "O:jacobian", kwlist, &vo)) return NULL;
  if (!(va = vector(vo, self->nv, "v"))) return NULL;
  memcpy(v, PyArray_DATA(va), (size_t)self->nv * sizeof *v);
  Py_DECREF(va);
  if (!(a = analysis_enter(self))) return NULL;
  call_begin(&self->c);
  rc = mbd_analysis_jacobian(a, v, J, (size_t)self->nv, &err);
  call_end(&self->c);
  if (call_result(self, rc, &err) < 0) return NULL;
  return mat_out(J, self->nv);
}

PyDoc_STRVAR(initial_doc,
"initial() -> ndarray (nv)\n\n"
"The model's own section point: the independent section variables of its\n"
"<initial> state (Table 2 for models/compass.xml).");

static PyObject *Model_initial(ModelObject *self, PyObject *unused)
{
  double v[16];
  mbd_err err = {0};
  mbd_analysis *a;
  int rc;
  (void)unused;
  if (!(a = analysis_enter(self))) return NULL;
  rc = mbd_analysis_initial(a, v, (size_t)self->nv, &err);
  self->busy = 0;
  if (rc != MBD_OK) return raise_mbd(&err, rc);
  return vec_out(v, self->nv);
}

/* ---- sweep ---- */

typedef struct sweep_rec {
  double *param, *v, *re, *im;
  npy_bool *ok, *stable;
  int nv;
} sweep_rec;

static int sweep_point(void *ctx, int i, int n, double param, int ok, const double *v,
                       const double *re, const double *im, int nv, int stable)
{
  sweep_rec *r = ctx;
  (void)n;
  r->param[i] = param;
  r->ok[i] = ok != 0;
  r->stable[i] = ok && stable;
  if (ok)
    for (int k = 0; k < nv; k++) {
      r->v[(size_t)i * nv + k] = v[k];
      r->re[(size_t)i * nv + k] = re[k];
      r->im[(size_t)i * nv + k] = im[k];
    }
  return 0;
}

PyDoc_STRVAR(sweep_doc,
"sweep(param, start, stop, num, guess=None) -> mbd.Sweep\n\n"
"Follow the fixed point from guess (default: the model's section point) along\n"
"the parameter `param` at num equally spaced values from start to stop\n"
"(continuation from the last solutions).  Returns arrays param, ok, v (NaN where\n"
"no fixed point was found), eigenvalues (complex), stable.  The Model's\n"
"parameter is left as it was.  Ctrl-C raises KeyboardInterrupt.");

static PyObject *Model_sweep(ModelObject *self, PyObject *args, PyObject *kw)
{
  static char *kwlist[] = {"param", "start", "stop", "num", "guess", NULL};
  const char *param;
  PyObject *so, *eo, *go = Py_None, *res = NULL;
  PyArrayObject *g = NULL;
  double from, to, v[16];
  int num, rc, done = 0;
  mbd_err err = {0};
  mbd_analysis *a;
  if (!PyArg_ParseTupleAndKeywords(args, kw, "sOOi|O:sweep", kwlist, &param, &so, &eo, &num, &go))
    return NULL;
  if (number(so, "start", &from) < 0 || number(eo, "stop", &to) < 0) return NULL;
  if (!isfinite(from) || !isfinite(to)) return PyErr_Format(PyExc_ValueError, "sweep: start and stop must be finite");
  if (num < 1 || num > 1000000) return PyErr_Format(PyExc_ValueError, "sweep: num must be 1 to 1000000, not %d", num);
  if (mbd_model_index(self->m, MBD_PARAM, param) < 0)
    return PyErr_Format(PyExc_KeyError, "model %s has no parameter '%s'", mbd_model_name(self->m), param);
  if (go != Py_None && !(g = vector(go, self->nv, "guess"))) return NULL;
  if (g) memcpy(v, PyArray_DATA(g), (size_t)self->nv * sizeof *v);
  Py_XDECREF(g);
  npy_intp n1 = num, n2[2] = {num, self->nv};
  PyObject *pa = PyArray_SimpleNew(1, &n1, NPY_DOUBLE), *oka = PyArray_ZEROS(1, &n1, NPY_BOOL, 0);
  PyObject *va = PyArray_SimpleNew(2, n2, NPY_DOUBLE), *sta = PyArray_ZEROS(1, &n1, NPY_BOOL, 0);
  PyObject *ea = PyArray_SimpleNew(2, n2, NPY_COMPLEX128);
  double *re = malloc(((size_t)num * self->nv + 1) * sizeof *re), *im = malloc(((size_t)num * self->nv + 1) * sizeof *im);
  if (!pa || !oka || !va || !sta || !ea || !re || !im) {
    if (!PyErr_Occurred()) PyErr_NoMemory();
    goto out;
  }
  sweep_rec r = {PyArray_DATA((PyArrayObject *)pa), PyArray_DATA((PyArrayObject *)va), re, im,
                 PyArray_DATA((PyArrayObject *)oka), PyArray_DATA((PyArrayObject *)sta), self->nv};
  for (int i = 0; i < num; i++) {
    r.param[i] = num > 1 ? from + (to - from) * i / (num - 1) : from;
    for (int k = 0; k < self->nv; k++) r.v[(size_t)i * self->nv + k] = re[(size_t)i * self->nv + k] =
                                                 im[(size_t)i * self->nv + k] = NAN;
  }
  if (!(a = analysis_enter(self))) goto out;
  call_begin(&self->c);
  rc = go != Py_None ? MBD_OK : mbd_analysis_initial(a, v, (size_t)self->nv, &err);
  if (rc == MBD_OK)
    rc = mbd_analysis_sweep(a, param, from, to, num, v, (size_t)self->nv, sweep_point, &r, &done, &err);
  call_end(&self->c);
  if (call_result(self, rc, &err) < 0) goto out;
  npy_cdouble *e = PyArray_DATA((PyArrayObject *)ea);
  for (size_t k = 0; k < (size_t)num * self->nv; k++) {
    e[k].real = re[k];
    e[k].imag = im[k];
  }
  if (!(res = PyStructSequence_New(&SweepType))) goto out;
  PyStructSequence_SET_ITEM(res, 0, pa);
  PyStructSequence_SET_ITEM(res, 1, oka);
  PyStructSequence_SET_ITEM(res, 2, va);
  PyStructSequence_SET_ITEM(res, 3, ea);
  PyStructSequence_SET_ITEM(res, 4, sta);
  pa = oka = va = ea = sta = NULL;
out:
  Py_XDECREF(pa), Py_XDECREF(oka), Py_XDECREF(va), Py_XDECREF(ea), Py_XDECREF(sta);
  free(re);
  free(im);
  return res;
}

/* ---- basin ---- */

/* an axis (var, lo, hi, n): var a section name or index */
static int axis(ModelObject *self, PyObject *o, const char *what, int *iv, double *lo, double *hi, int *n)
{
  PyObject *var, *lo_o, *hi_o, *n_o;
  if (!PyTuple_Check(o) || PyTuple_GET_SIZE(o) != 4) {
    PyErr_Format(PyExc_TypeError, "basin: %s must be a tuple (variable, low, high, cells)", what);
    return -1;
  }
  var = PyTuple_GET_ITEM(o, 0), lo_o = PyTuple_GET_ITEM(o, 1), hi_o = PyTuple_GET_ITEM(o, 2);
  n_o = PyTuple_GET_ITEM(o, 3);
  if (PyUnicode_Check(var)) {
    const char *name = PyUnicode_AsUTF8(var);
    if (!name) return -1;
    if ((*iv = mbd_model_index(self->m, MBD_SECTION, name)) < 0) {
      PyErr_Format(PyExc_ValueError, "basin: %s: '%s' is not a section variable of model %s", what, name,
                   mbd_model_name(self->m));
      return -1;
    }
  } else if (PyLong_Check(var) && !PyBool_Check(var)) {
    long k = PyLong_AsLong(var);
    if (k < 0 || k >= self->nv) {
      if (!PyErr_Occurred())
        PyErr_Format(PyExc_ValueError, "basin: %s: section variable %ld out of range 0..%d", what, k, self->nv - 1);
      return -1;
    }
    *iv = (int)k;
  } else {
    PyErr_Format(PyExc_TypeError, "basin: %s: the variable is a section variable's name or index", what);
    return -1;
  }
  if (number(lo_o, "basin: low", lo) < 0 || number(hi_o, "basin: high", hi) < 0) return -1;
  if (!PyLong_Check(n_o) || PyBool_Check(n_o)) {
    PyErr_Format(PyExc_TypeError, "basin: %s: the number of cells must be an int", what);
    return -1;
  }
  long k = PyLong_AsLong(n_o);
  if (k < 1 || k > 100000) {
    if (!PyErr_Occurred()) PyErr_Format(PyExc_ValueError, "basin: %s: %ld cells (1 to 100000)", what, k);
    return -1;
  }
  if (!isfinite(*lo) || !isfinite(*hi) || *lo == *hi) {
    PyErr_Format(PyExc_ValueError, "basin: %s: the range must be finite and not empty", what);
    return -1;
  }
  *n = (int)k;
  return 0;
}

PyDoc_STRVAR(basin_doc,
"basin(vstar, x, y, steps=30, tol=1e-6, maps=False) -> ndarray (ny x nx) of int\n\n"
"The basin of attraction of the fixed point vstar on a slice of the section:\n"
"x and y are (variable, low, high, cells), the variable a name of\n"
"Model.section or its index; the other variables stay at vstar.  Each cell is\n"
"mapped from its centre at most `steps` times; the classes (cls[j, i] for\n"
"cell i along x, j along y) are mbd.CELL_CONVERGED, CELL_FELL,\n"
"CELL_OTHER_CYCLE, CELL_UNDECIDED, CELL_ERROR (names: mbd.CELL_CLASSES).\n"
"maps=True returns (classes, maps applied).  Ctrl-C raises KeyboardInterrupt.");

static PyObject *Model_basin(ModelObject *self, PyObject *args, PyObject *kw)
{
  static char *kwlist[] = {"vstar", "x", "y", "steps", "tol", "maps", NULL};
  PyObject *vo, *xo, *yo, *tol_o = NULL, *cls = NULL, *maps = NULL;
  PyArrayObject *va;
  int steps = 30, want_maps = 0, ix, iy, nx, ny, rc;
  double vstar[16], x0, x1, y0, y1, tol = 1e-6;
  mbd_err err = {0};
  mbd_analysis *a;
  if (!PyArg_ParseTupleAndKeywords(args, kw, "OOO|iOp:basin", kwlist, &vo, &xo, &yo, &steps, &tol_o,
                                   &want_maps))
    return NULL;
  if (tol_o && number(tol_o, "tol", &tol) < 0) return NULL;
  if (!(tol > 0) || !isfinite(tol)) return PyErr_Format(PyExc_ValueError, "basin: tol must be positive");
  if (steps < 1 || steps > 100000) return PyErr_Format(PyExc_ValueError, "basin: steps must be 1 to 100000");
  if (!(va = vector(vo, self->nv, "vstar"))) return NULL;
  memcpy(vstar, PyArray_DATA(va), (size_t)self->nv * sizeof *vstar);
  Py_DECREF(va);
  if (axis(self, xo, "x", &ix, &x0, &x1, &nx) < 0 || axis(self, yo, "y", &iy, &y0, &y1, &ny) < 0) return NULL;
  if (ix == iy) return PyErr_Format(PyExc_ValueError, "basin: x and y are the same section variable");
  if ((double)nx * ny > 1e7) return PyErr_Format(PyExc_ValueError, "basin: %d x %d cells (at most 1e7)", nx, ny);
  npy_intp dims[2] = {ny, nx};
  if (!(cls = PyArray_SimpleNew(2, dims, NPY_INT)) || (want_maps && !(maps = PyArray_SimpleNew(2, dims, NPY_INT))))
    goto fail;
  if (!(a = analysis_enter(self))) goto fail;
  call_begin(&self->c);
  rc = mbd_analysis_basin(a, vstar, (size_t)self->nv, ix, x0, x1, nx, iy, y0, y1, ny, steps, tol,
                          PyArray_DATA((PyArrayObject *)cls), maps ? PyArray_DATA((PyArrayObject *)maps) : NULL,
                          NULL, NULL, &err);
  call_end(&self->c);
  if (call_result(self, rc, &err) < 0) goto fail;
  if (!maps) return cls;
  PyObject *t = PyTuple_Pack(2, cls, maps);
  Py_DECREF(cls);
  Py_DECREF(maps);
  return t;
fail:
  Py_XDECREF(cls);
  Py_XDECREF(maps);
  return NULL;
}

/* ---- simulate ---- */

typedef struct sample_event {
  int kind, contact;
  double t;
  size_t index;
} sample_event;

typedef struct sim_rec {
  call *c;
  size_t n, cap, max;      /* samples, room, the limit */
  int nq, nl;
  double *t, *q, *qd, *lam;
  sample_event *ev;
  size_t nev, ev_cap;
  int full, oom;
} sim_rec;

static int grow(void **p, size_t n, size_t size)
{
  void *x = realloc(*p, n * size + 1);
  if (!x) return -1;
  *p = x;
  return 0;
}

static int on_sample(void *ctx, const mbd_state *s, int kind, int contact)
{
  sim_rec *r = ctx;
  if (call_poll(r->c)) return 1;
  if (r->n == r->max) {
    r->full = 1;
    return 1;
  }
  if (r->n == r->cap) {
    size_t cap = r->cap ? 2 * r->cap : 4096;
    if (cap > r->max) cap = r->max;
    if (grow((void **)&r->t, cap, sizeof(double)) || grow((void **)&r->q, cap * r->nq, sizeof(double)) ||
        grow((void **)&r->qd, cap * r->nq, sizeof(double)) || grow((void **)&r->lam, cap * r->nl, sizeof(double))) {
      r->oom = 1;
      return 1;
    }
    r->cap = cap;
  }
  r->t[r->n] = mbd_state_time(s);
  if (mbd_state_get(s, MBD_VEC_Q, r->q + r->n * r->nq, (size_t)r->nq, NULL) != MBD_OK ||
      mbd_state_get(s, MBD_VEC_QD, r->qd + r->n * r->nq, (size_t)r->nq, NULL) != MBD_OK ||
      (r->nl > 0 && mbd_state_get(s, MBD_VEC_LAMBDA, r->lam + r->n * r->nl, (size_t)r->nl, NULL) != MBD_OK)) {
    r->oom = 1;   /* (cannot happen: the sizes are the state's) */
    return 1;
  }
  if (kind != MBD_SAMPLE_STEP) {
    if (r->nev == r->ev_cap) {
      size_t cap = r->ev_cap ? 2 * r->ev_cap : 64;
      if (grow((void **)&r->ev, cap, sizeof *r->ev)) {
        r->oom = 1;
        return 1;
      }
      r->ev_cap = cap;
    }
    r->ev[r->nev++] = (sample_event){kind, contact, r->t[r->n], r->n};
  }
  r->n++;
  return 0;
}

static PyObject *rows_out(const double *x, size_t n, int w)
{
  npy_intp dims[2] = {(npy_intp)n, w};
  PyObject *a = PyArray_SimpleNew(2, dims, NPY_DOUBLE);
  if (a && n > 0 && w > 0) memcpy(PyArray_DATA((PyArrayObject *)a), x, n * (size_t)w * sizeof *x);
  return a;
}

static const char *event_kind(int kind)
{
  switch (kind) {
  case MBD_SAMPLE_IMPACT_BEFORE: return "impact-before";
  case MBD_SAMPLE_IMPACT_AFTER: return "impact-after";
  case MBD_SAMPLE_LIFTOFF: return "liftoff";
  case MBD_SAMPLE_FAIL: return "fail";
  case MBD_SAMPLE_SLIP: return "slip";
  }
  return "step";
}

static PyObject *traj_result(ModelObject *self, const sim_rec *r, int outcome, int steps_done)
{
  PyObject *res = PyStructSequence_New(&TrajectoryType), *ev = PyList_New((Py_ssize_t)r->nev);
  PyObject *t = NULL, *items[7] = {NULL};
  if (!res || !ev) goto fail;
  for (size_t k = 0; k < r->nev; k++) {
    const sample_event *e = &r->ev[k];
    PyObject *x = PyStructSequence_New(&EventType), *c;
    if (!x) goto fail;
    if (e->kind == MBD_SAMPLE_FAIL || e->contact < 0 || e->contact >= self->nc) c = PyLong_FromLong(e->contact);
    else c = name_of(self->m, MBD_CONTACT, e->contact);
    PyObject *kk = PyUnicode_FromString(event_kind(e->kind)), *tt = PyFloat_FromDouble(e->t);
    PyObject *ii = PyLong_FromSize_t(e->index);
    if (!c || !kk || !tt || !ii) {
      Py_XDECREF(c), Py_XDECREF(kk), Py_XDECREF(tt), Py_XDECREF(ii);
      Py_DECREF(x);
      goto fail;
    }
    PyStructSequence_SET_ITEM(x, 0, kk);
    PyStructSequence_SET_ITEM(x, 1, tt);
    PyStructSequence_SET_ITEM(x, 2, c);
    PyStructSequence_SET_ITEM(x, 3, ii);
    PyList_SET_ITEM(ev, (Py_ssize_t)k, x);
  }
  npy_intp n = (npy_intp)r->n;
  if (!(t = PyArray_SimpleNew(1, &n, NPY_DOUBLE))) goto fail;
  if (r->n) memcpy(PyArray_DATA((PyArrayObject *)t), r->t, r->n * sizeof(double));
  items[0] = t;
  items[1] = rows_out(r->q, r->n, r->nq);
  items[2] = rows_out(r->qd, r->n, r->nq);
  items[3] = rows_out(r->lam, r->n, r->nl);
  items[4] = ev;
  items[5] = PyUnicode_FromString(mbd_run_outcome_name(outcome));
  items[6] = PyLong_FromLong(steps_done);
  t = ev = NULL;
  for (int i = 0; i < 7; i++)
    if (!items[i]) goto fail;
  for (int i = 0; i < 7; i++) PyStructSequence_SET_ITEM(res, i, items[i]);
  return res;
fail:
  for (int i = 0; i < 7; i++) Py_XDECREF(items[i]);
  Py_XDECREF(t);
  Py_XDECREF(ev);
  Py_XDECREF(res);
  return NULL;
}

PyDoc_STRVAR(simulate_doc,
"simulate(steps=10, t_end=inf, v=None, max_samples=1000000) -> mbd.Trajectory\n\n"
"Simulate from the model's <initial> state at the Model's parameters (or from\n"
"the section point v: its independent values, the rest completed on the\n"
"constraints) until `steps` foot impacts (0: no limit), an outcome (a fall,\n"
"a stop, ...) or the time t_end; one of steps and t_end must bound the run.\n"
"Returns arrays t (n), q, qd (n x nq), lam (n x ncomp) of every sample (the\n"
"start, every integrator step, before and after every event), the events,\n"
"the outcome and the foot impacts.  A run that needs more than max_samples\n"
"samples raises mbd.Error.  Ctrl-C raises KeyboardInterrupt.");

static PyObject *Model_simulate(ModelObject *self, PyObject *args, PyObject *kw)
{
  static char *kwlist[] = {"steps", "t_end", "v", "max_samples", NULL};
  int steps = 10, outcome = 0, steps_done = 0, rc;
  PyObject *te_o = NULL, *vo = Py_None, *res = NULL, *k, *val;
  Py_ssize_t max_samples = 1000000, pos = 0;
  double t_end = INFINITY, v[16];
  PyArrayObject *va = NULL;
  mbd_err err = {0};
  mbd_state *s = NULL;
  sim_rec r;
  if (!PyArg_ParseTupleAndKeywords(args, kw, "|iOOn:simulate", kwlist, &steps, &te_o, &vo, &max_samples))
    return NULL;
  if (te_o && number(te_o, "t_end", &t_end) < 0) return NULL;
  if (steps < 0) return PyErr_Format(PyExc_ValueError, "simulate: steps must be >= 0, not %d", steps);
  if (isnan(t_end) || (steps == 0 && !isfinite(t_end)))
    return PyErr_Format(PyExc_ValueError, "simulate: give steps > 0 or a finite t_end (the run must end)");
  if (max_samples < 1) return PyErr_Format(PyExc_ValueError, "simulate: max_samples must be >= 1");
  if (vo != Py_None) {
    if (self->nv <= 0) return raise_mbd(&self->a_err, MBD_EMODEL);
    if (!(va = vector(vo, self->nv, "v"))) return NULL;
    memcpy(v, PyArray_DATA(va), (size_t)self->nv * sizeof *v);
    Py_DECREF(va);
  }
  if (busy_enter(self) < 0) return NULL;
  memset(&r, 0, sizeof r);
  if (!(s = mbd_state_new(self->m, &err))) goto lib_error;
  rc = mbd_state_set(s, MBD_VEC_PARAMS, self->p, (size_t)self->np, &err);
  while (rc == MBD_OK && PyDict_Next(self->state_opts, &pos, &k, &val))
    rc = mbd_state_set_option(s, PyUnicode_AsUTF8(k), PyUnicode_AsUTF8(val), &err);
  if (rc == MBD_OK) rc = mbd_state_reset(s, &err);
  if (rc == MBD_OK && vo != Py_None) rc = mbd_state_set_section(s, v, (size_t)self->nv, &err);
  if (rc != MBD_OK) goto lib_error;
  r.c = &self->c;
  r.max = (size_t)max_samples;
  r.nq = self->nq;
  r.nl = mbd_state_size(s, MBD_VEC_LAMBDA);
  call_begin(&self->c);
  rc = mbd_state_simulate(s, steps, t_end, on_sample, &r, &outcome, &steps_done, &err);
  call_end(&self->c);
  mbd_state_free(s);
  s = NULL;
  if (call_result(self, rc, &err) < 0) goto out;
  if (r.oom) {
    PyErr_NoMemory();
    goto out;
  }
  if (r.full) {
    err.code = MBD_ELIMIT;
    snprintf(err.msg, sizeof err.msg, "simulate: the run needs more than max_samples = %zd samples "
             "(t = %.6g after %d steps): ask for fewer steps or raise max_samples", max_samples,
             r.n ? r.t[r.n - 1] : 0.0, steps_done);
    raise_mbd(&err, MBD_ELIMIT);
    goto out;
  }
  res = traj_result(self, &r, outcome, steps_done);
  goto out;
lib_error:
  mbd_state_free(s);
  self->busy = 0;
  raise_mbd(&err, err.code ? err.code : MBD_ENOMEM);
out:
  free(r.t), free(r.q), free(r.qd), free(r.lam), free(r.ev);
  return res;
}

static PyObject *Model_repr(ModelObject *self)
{
  return PyUnicode_FromFormat("<mbd.Model %s: %d coordinates, %d parameters, %d contacts, %d section "
                              "variables>", mbd_model_name(self->m), self->nq, self->np, self->nc,
                              self->nv);
}

static PyMethodDef Model_methods[] = {
  {"from_string", (PyCFunction)(void (*)(void))Model_from_string, METH_VARARGS | METH_KEYWORDS | METH_CLASS,
   from_string_doc},
  {"set_option", (PyCFunction)Model_set_option, METH_VARARGS, set_option_doc},
  {"initial", (PyCFunction)Model_initial, METH_NOARGS, initial_doc},
  {"step_map", (PyCFunction)(void (*)(void))Model_step_map, METH_VARARGS | METH_KEYWORDS, step_map_doc},
  {"jacobian", (PyCFunction)(void (*)(void))Model_jacobian, METH_VARARGS | METH_KEYWORDS, jacobian_doc},
  {"fixedpoint", (PyCFunction)(void (*)(void))Model_fixedpoint, METH_VARARGS | METH_KEYWORDS, fixedpoint_doc},
  {"stability", (PyCFunction)(void (*)(void))Model_stability, METH_VARARGS | METH_KEYWORDS, stability_doc},
  {"simulate", (PyCFunction)(void (*)(void))Model_simulate, METH_VARARGS | METH_KEYWORDS, simulate_doc},
  {"sweep", (PyCFunction)(void (*)(void))Model_sweep, METH_VARARGS | METH_KEYWORDS, sweep_doc},
  {"basin", (PyCFunction)(void (*)(void))Model_basin, METH_VARARGS | METH_KEYWORDS, basin_doc},
  {NULL, NULL, 0, NULL}};

static PyGetSetDef Model_getset[] = {
  {"name", (getter)Model_get_name, NULL, "The <model name>.", NULL},
  {"dim", (getter)Model_get_dim, NULL, "2 (planar) or 3.", NULL},
  {"coordinates", (getter)Model_get_items, NULL, "Names of the generalized coordinates q (tuple).",
   (void *)(intptr_t)MBD_COORD},
  {"section", (getter)Model_get_items, NULL,
   "Names of the Poincaré section's independent variables v (tuple; a rate is \"phi1'\"; empty "
   "without a <section>).", (void *)(intptr_t)MBD_SECTION},
  {"contacts", (getter)Model_get_items, NULL, "Names of the unilateral contacts (tuple).",
   (void *)(intptr_t)MBD_CONTACT},
  {"params", (getter)Model_get_params, (setter)Model_set_params,
   "The parameters: a live mapping (m.params['gamma'] = 0.02); assigning a dict sets the names it "
   "has.", NULL},
  {NULL, NULL, NULL, NULL, NULL}};

PyDoc_STRVAR(Model_doc,
"Model(path, **params)\n\n"
"A compiled libmbd model (doc/model-format.md) with its parameters, integrator\n"
"and analysis options.  Keyword arguments override parameters, as numbers or\n"
"expressions of the other parameters: Model('models/compass.xml', gamma=0.02).\n"
"A bad file raises mbd.Error naming file, line and element.\n\n"
"Analyses of the Poincaré map (models with a <section>): initial, step_map,\n"
"jacobian, fixedpoint, stability, sweep, basin; simulation: simulate.  Long\n"
"calls release the GIL and stop on Ctrl-C (KeyboardInterrupt).  A Model is\n"
"used by one thread at a time (another gets RuntimeError while it is busy).");

static PyTypeObject ModelType = {
  PyVarObject_HEAD_INIT(NULL, 0)
  .tp_name = "mbd.Model",
  .tp_basicsize = sizeof(ModelObject),
  .tp_dealloc = (destructor)Model_dealloc,
  .tp_repr = (reprfunc)Model_repr,
  .tp_flags = Py_TPFLAGS_DEFAULT,
  .tp_doc = Model_doc,
  .tp_methods = Model_methods,
  .tp_getset = Model_getset,
  .tp_new = Model_new,
};

/* ---- the module ---- */

PyDoc_STRVAR(module_doc,
"mbd -- libmbd, multibody dynamics of passive walkers, from Python.\n\n"
"    import mbd\n"
"    m = mbd.Model('models/compass.xml')\n"
"    fp = m.fixedpoint([0.15, -1.0, -1.0])\n"
"    fp.v            # array([ 0.20154469, -1.40516316, -1.12045882])\n"
"    fp.eigenvalues  # 0.65445, 0.217181 +- 0.303655j (Wisse & Schwab 2005)\n\n"
"Model is the one class; results are mbd.FixedPoint, Step, Trajectory, Event\n"
"and Sweep (named tuples).  Errors of the library raise mbd.Error (.code,\n"
".strerror); wrong argument types and shapes TypeError and ValueError.\n"
"doc/python.md is the manual.");

static struct PyModuleDef mbd_module = {PyModuleDef_HEAD_INIT, "mbd", module_doc, -1, NULL, NULL, NULL, NULL, NULL};

PyMODINIT_FUNC PyInit_mbd(void);   /* (the one exported name) */
PyMODINIT_FUNC PyInit_mbd(void)
{
  PyObject *mod, *classes;
  import_array();
  if (PyType_Ready(&ModelType) < 0 || PyType_Ready(&ParamsType) < 0) return NULL;
  if ((!FixedPointType.tp_name && PyStructSequence_InitType2(&FixedPointType, &fp_desc) < 0) ||
      (!StepType.tp_name && PyStructSequence_InitType2(&StepType, &step_desc) < 0) ||
      (!EventType.tp_name && PyStructSequence_InitType2(&EventType, &event_desc) < 0) ||
      (!TrajectoryType.tp_name && PyStructSequence_InitType2(&TrajectoryType, &traj_desc) < 0) ||
      (!SweepType.tp_name && PyStructSequence_InitType2(&SweepType, &sweep_desc) < 0))
    return NULL;
  if (!(mod = PyModule_Create(&mbd_module))) return NULL;
  Error = PyErr_NewExceptionWithDoc("mbd.Error",
                                    "An error of libmbd: str(e) is the library's message (file, line, "
                                    "element for a model), e.code the MBD_E* code (negative), "
                                    "e.strerror its text.", NULL, NULL);
  if (!Error || PyModule_AddObjectRef(mod, "Error", Error) < 0 ||
      PyModule_AddObjectRef(mod, "Model", (PyObject *)&ModelType) < 0 ||
      PyModule_AddObjectRef(mod, "Params", (PyObject *)&ParamsType) < 0 ||
      PyModule_AddObjectRef(mod, "FixedPoint", (PyObject *)&FixedPointType) < 0 ||
      PyModule_AddObjectRef(mod, "Step", (PyObject *)&StepType) < 0 ||
      PyModule_AddObjectRef(mod, "Event", (PyObject *)&EventType) < 0 ||
      PyModule_AddObjectRef(mod, "Trajectory", (PyObject *)&TrajectoryType) < 0 ||
      PyModule_AddObjectRef(mod, "Sweep", (PyObject *)&SweepType) < 0 ||
      PyModule_AddStringConstant(mod, "__version__", mbd_version()) < 0 ||
      PyModule_AddIntConstant(mod, "api_version", mbd_api_version()) < 0)
    goto fail;
#define CODE(name, value, text) if (PyModule_AddIntConstant(mod, #name + 4, value) < 0) goto fail;
  MBD_CODES(CODE)
#undef CODE
  if (!(classes = PyTuple_New(MBD_CELL_ERROR + 1))) goto fail;
  for (int i = 0; i <= MBD_CELL_ERROR; i++) PyTuple_SET_ITEM(classes, i, PyUnicode_FromString(mbd_cell_class_name(i)));
  if (PyModule_AddObjectRef(mod, "CELL_CLASSES", classes) < 0) {
    Py_DECREF(classes);
    goto fail;
  }
  Py_DECREF(classes);
  if (PyModule_AddIntConstant(mod, "CELL_NOT_COMPUTED", MBD_CELL_NOT_COMPUTED) < 0 ||
      PyModule_AddIntConstant(mod, "CELL_CONVERGED", MBD_CELL_CONVERGED) < 0 ||
      PyModule_AddIntConstant(mod, "CELL_FELL", MBD_CELL_FELL) < 0 ||
      PyModule_AddIntConstant(mod, "CELL_OTHER_CYCLE", MBD_CELL_OTHER_CYCLE) < 0 ||
      PyModule_AddIntConstant(mod, "CELL_UNDECIDED", MBD_CELL_UNDECIDED) < 0 ||
      PyModule_AddIntConstant(mod, "CELL_ERROR", MBD_CELL_ERROR) < 0)
    goto fail;
  return mod;
fail:
  Py_DECREF(mod);
  return NULL;
}
