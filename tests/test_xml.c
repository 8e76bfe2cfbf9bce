/* tests/test_xml.c — the model file reader (libmbd/xml).
 *
 * Good files are checked field by field; every bad input is checked for its
 * code and for a message that names the file, the line and the element.  The
 * fixtures live in tests/xml/ (found through MBD_SRCDIR); the large and deep
 * inputs are generated here into /tmp. */
#include <errno.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <unistd.h>

#include "libmbd/util/alloc.h"
#include "libmbd/util/err.h"
#include "libmbd/xml/spec.h"
#include "libmbd/xml/spec_cache.h"
#include "libmbd/xml/xml.h"
#include "tests/tap.h"

#ifndef MBD_SRCDIR
#define MBD_SRCDIR "."
#endif



static char path_buf[4096];

static const char *fixture(const char *name)
{
  const char *dir = getenv("MBD_SRCDIR");
  snprintf(path_buf, sizeof path_buf, "%s/tests/xml/%s", dir ? dir : MBD_SRCDIR, name);
  return path_buf;
}

static int streq(const char *a, const char *b)
{
  return a && b && strcmp(a, b) == 0;
}

static double now(void)
{
  struct timespec t;
  clock_gettime(CLOCK_MONOTONIC, &t);
  return (double)t.tv_sec + 1e-9 * (double)t.tv_nsec;
}

static char *tmp_path(const char *name)
{
  static char buf[256];
  snprintf(buf, sizeof buf, "/tmp/mbd_test_xml_%ld_%s", (long)getpid(), name);
  return buf;
}

static int write_file(const char *path, const char *text, size_t len)
{
  FILE *f = fopen(path, "wb");
  size_t w;
  if (!f) return -1;
  w = fwrite(text, 1, len, f);
  return fclose(f) == 0 && w == len ? 0 : -1;
}

/* "…file:line: …element…" with the expected code */
static void check_err(const char *what, mbd_spec *s, const mbd_err *e, int code,
                      const char *file, long line, const char *element)
{
  char where[512];
  int ok;
  snprintf(where, sizeof where, "%s:%ld:", file, line);
  ok = !s && e->code == code && strstr(e->msg, where) && (!element || strstr(e->msg, element));
  tap_ok(ok, "%s: code %d (want %d), message \"%s\"", what, e->code, code, e->msg);
  mbd_spec_free(s);
}

/* ---- good files ---- */

static void test_compass(void)
{
  mbd_err e;
  mbd_spec *s = mbd_xml_load(fixture("compass.xml"), &e);
  const mbd_spec_body *b;
  double t0, dt;
  int i, n = 40;
  if (!tap_ok(s != NULL, "compass.xml loads (%s)", s ? "ok" : e.msg)) return;
  tap_ok(streq(s->name, "compass-round-feet") && streq(s->gravity, "g") &&
             streq(s->slope, "gamma") && s->world_loc.line == 7,
         "compass: model name, world gravity/slope, world line 7");
  tap_ok(s->n_params == 8 && streq(s->params[0].name, "g") && streq(s->params[0].value, "9.81") &&
             streq(s->params[0].unit, "m/s^2") && streq(s->params[0].desc, "gravity") &&
             streq(s->params[7].name, "I") && streq(s->params[7].value, "0.01") &&
             !s->params[7].unit && !s->params[7].desc && s->params[4].loc.line == 5,
         "compass: 8 params in document order with unit/desc, absent ones NULL");
  tap_ok(s->n_bodies == 3 && streq(s->bodies[0].name, "hip") && s->bodies[0].parent == -1 &&
             streq(s->bodies[1].name, "leg1") && s->bodies[1].parent == 0 &&
             streq(s->bodies[2].name, "leg2") && s->bodies[2].parent == 0,
         "compass: bodies hip, leg1, leg2 with parents -1, 0, 0");
  b = &s->bodies[0];
  tap_ok(b->n_joints == 2 && b->joints[0].type == MBD_JOINT_SLIDE && streq(b->joints[0].name, "xh") &&
             streq(b->joints[0].axis[0], "1") && streq(b->joints[0].axis[1], "0") &&
             streq(b->joints[1].axis[0], "0") && streq(b->joints[1].axis[1], "1") &&
             b->joints[1].loc.line == 10,
         "compass: hip slides xh (1 0) and yh (0 1)");
  tap_ok(b->n_masses == 1 && streq(b->masses[0].name, "hipmass") && streq(b->masses[0].mass, "0") &&
             !b->masses[0].inertia && streq(b->masses[0].pos[0], "0") &&
             streq(b->masses[0].pos[1], "0"),
         "compass: hip point mass without inertia");
  b = &s->bodies[1];
  tap_ok(b->n_joints == 1 && b->joints[0].type == MBD_JOINT_HINGE && !b->joints[0].axis[0] &&
             b->n_masses == 1 && streq(b->masses[0].name, "leg1") &&
             streq(b->masses[0].inertia, "I") && streq(b->masses[0].pos[0], "w") &&
             streq(b->masses[0].pos[1], "-c") && streq(b->pos[0], "0") && streq(b->pos[1], "0"),
         "compass: leg1 hinge, inertial named after the body, com (w, -c)");
  tap_ok(s->n_contacts == 2 && streq(s->contacts[0].name, "foot1") && s->contacts[0].body == 1 &&
             s->contacts[0].kind == MBD_CONTACT_CIRCLE && s->contacts[0].liftoff == MBD_LIFTOFF_FAIL &&
             streq(s->contacts[0].center[0], "0") && streq(s->contacts[0].center[1], "-(l-r)") &&
             streq(s->contacts[0].radius, "r") && s->contacts[1].body == 2 &&
             s->contacts[1].loc.line == 20,
         "compass: contacts foot1 on leg1, foot2 on leg2, centre (0, -(l-r))");
  tap_ok(s->n_forces == 2 && s->forces[0].kind == MBD_FORCE_SPRING &&
             streq(s->forces[0].body1, "leg1") && streq(s->forces[0].body2, "leg2") &&
             streq(s->forces[0].stiffness, "0") && s->forces[1].kind == MBD_FORCE_TORQUE &&
             streq(s->forces[1].body2, "leg1") && !s->forces[1].body1 &&
             streq(s->forces[1].value, "0"),
         "compass: hip spring and ankle torque (body2 = the body)");
  tap_ok(s->n_guards == 2 && streq(s->guards[0].contact, "foot2") &&
             streq(s->guards[0].when, "0 > phi1 and phi2 - phi1 > 0.05") && s->n_fails == 1 &&
             streq(s->fails[0].when, "0.5*l > yh"),
         "compass: guards and fail kept as text");
  tap_ok(s->has_section && streq(s->section.after, "foot2") && s->section.n_independent == 3 &&
             streq(s->section.independent[1], "phi1'") && s->section.n_swaps == 2 &&
             streq(s->section.swaps[1].a, "foot1") && streq(s->section.swaps[1].b, "foot2"),
         "compass: section after foot2, independent phi1 phi1' phi2', two swaps");
  tap_ok(s->has_initial && s->initial.n_active == 1 && streq(s->initial.active[0], "foot1") &&
             s->initial.n_touching == 1 && streq(s->initial.touching[0], "foot2") &&
             s->initial.n_coords == 2 && streq(s->initial.coords[1].value, "-phi1") &&
             streq(s->initial.coords[1].rate, "-1.1205"),
         "compass: initial active foot1, touching foot2, two coordinates");
  mbd_spec_free(s);

  t0 = now();
  for (i = 0; i < n; i++) mbd_spec_free(mbd_xml_load(fixture("compass.xml"), &e));
  dt = (now() - t0) / n;
  tap_diag("compass.xml load: %.3f ms (parse, schema, walk)", 1e3 * dt);
  /* speed is measured by benchmarks, not checked by tests */
}

static void test_all(void)
{
  mbd_err e;
  mbd_spec *s = mbd_xml_load(fixture("all.xml"), &e);
  const mbd_spec_body *b;
  const mbd_spec_contact *c;
  const mbd_spec_force *f;
  const char *file = fixture("all.xml");
  if (!tap_ok(s != NULL, "all.xml loads (%s)", s ? "ok" : e.msg)) return;
  tap_ok(streq(s->file, file) && s->bodies[2].loc.file == s->file &&
             streq(s->bodies[2].loc.element, "body") && s->bodies[2].loc.line == 16,
         "all: file kept; locations point into it with element and line");
  tap_ok(streq(s->name, "kneed walker") && streq(s->params[1].value, "0.0385") &&
             streq(s->params[1].unit, "") && streq(s->params[1].desc, "") && s->params[1].loc.line == 5,
         "all: values trimmed; empty unit and desc kept as \"\"");
  tap_ok(s->n_bodies == 3 && s->bodies[0].parent == -1 && s->bodies[1].parent == 0 &&
             s->bodies[2].parent == 1 && streq(s->bodies[2].name, "shank"),
         "all: three nested bodies in pre-order with parents -1, 0, 1");
  b = &s->bodies[0];
  tap_ok(streq(b->pos[0], "2.385") && streq(b->pos[1], "-(0.5*(l - r))"),
         "all: pos split at the depth-0 comma and trimmed (%s | %s)", b->pos[0], b->pos[1]);
  tap_ok(streq(b->joints[0].axis[0], "cos(gamma)") && streq(b->joints[0].axis[1], "sin(gamma)") &&
             streq(b->joints[1].axis[0], "0") && streq(b->joints[1].axis[1], "1"),
         "all: axis \"cos(gamma) sin(gamma)\" split at white space, \" 0,1 \" at the comma");
  tap_ok(b->n_masses == 1 && !b->masses[0].name && !b->masses[0].inertia &&
             streq(b->masses[0].pos[0], "0.125") && streq(b->masses[0].pos[1], "-(a,b)"),
         "all: unnamed point mass; a comma inside parentheses does not split");
  b = &s->bodies[1];
  tap_ok(b->n_masses == 2 && streq(b->masses[0].name, "thighmass") &&
             streq(b->masses[0].inertia, "I1") && streq(b->masses[0].pos[1], "-c1") &&
             streq(b->masses[1].name, "knee_cap") && !b->masses[1].inertia &&
             streq(b->masses[1].pos[0], "0") && streq(b->masses[1].pos[1], "0") &&
             streq(b->masses[1].loc.element, "mass") && streq(b->masses[0].loc.element, "inertial"),
         "all: named inertial and point mass in order, absent pos = (0, 0)");
  b = &s->bodies[2];
  tap_ok(streq(b->pos[0], "0") && streq(b->pos[1], "-l1") && streq(b->masses[0].name, "shank") &&
             streq(b->masses[0].pos[0], "0") && streq(b->masses[0].pos[1], "0"),
         "all: shank pos (0, -l1), inertial without com at (0, 0)");
  tap_ok(s->n_contacts == 4, "all: four contacts (circles and stops)");
  c = s->contacts;
  tap_ok(streq(c[0].name, "foot1") && c[0].kind == MBD_CONTACT_CIRCLE && c[0].body == 2 &&
             c[0].liftoff == MBD_LIFTOFF_RELEASE && streq(c[0].center[1], "-(l2-r)") &&
             !c[0].joint && !c[0].min && !c[0].max,
         "all: foot1 circle on shank, default liftoff release");
  tap_ok(streq(c[1].name, "knee1") && c[1].kind == MBD_CONTACT_STOP && c[1].body == 2 &&
             streq(c[1].joint, "k1") && !c[1].min && streq(c[1].max, "0") &&
             c[1].liftoff == MBD_LIFTOFF_RELEASE && !c[1].center[0] && !c[1].radius &&
             streq(c[1].loc.element, "stop") && c[1].loc.line == 20,
         "all: knee1 stop on shank with max only");
  tap_ok(streq(c[2].name, "hipstop") && c[2].kind == MBD_CONTACT_STOP && c[2].body == 1 &&
             streq(c[2].min, "-1.25") && !c[2].max && c[2].liftoff == MBD_LIFTOFF_FAIL,
         "all: hipstop on thigh with min and liftoff fail (document order after the shank)");
  tap_ok(streq(c[3].name, "seat") && c[3].body == 0 && streq(c[3].radius, "0") &&
             c[3].liftoff == MBD_LIFTOFF_FAIL,
         "all: seat contact on hip after its child bodies");
  f = s->forces;
  tap_ok(s->n_forces == 3 && f[0].kind == MBD_FORCE_SPRING && streq(f[0].damping, "d") &&
             streq(f[0].rest, "0.3") && f[1].kind == MBD_FORCE_SPRING && !f[1].body1 &&
             streq(f[1].body2, "thigh") && !f[1].damping && !f[1].rest &&
             f[2].kind == MBD_FORCE_TORQUE && streq(f[2].body2, "shank") &&
             streq(f[2].value, "-0.75*sin(t)") && !f[2].stiffness && streq(f[2].loc.element, "torque"),
         "all: springs (with and without body1/damping/rest) and a torque");
  tap_ok(s->n_guards == 1 && streq(s->guards[0].when, "0 > phi1 and not (k1 < -0.1) && yh >= 0"),
         "all: &gt; &lt; &amp; are decoded in expressions (%s)", s->guards[0].when);
  tap_ok(s->n_fails == 2 && streq(s->fails[1].name, "stuck") && s->fails[1].loc.line == 31,
         "all: two fails");
  tap_ok(s->has_section && s->section.n_independent == 3 &&
             streq(s->section.independent[0], "phi1") && streq(s->section.independent[1], "phi1'") &&
             streq(s->section.independent[2], "k1'") && s->section.n_swaps == 1 &&
             s->section.swaps[0].loc.line == 34 && s->section.loc.line == 32,
         "all: independent list across a line break, primes kept; a two-line tag has its first line");
  tap_ok(s->has_initial && s->initial.n_active == 2 && streq(s->initial.active[1], "knee1") &&
             s->initial.n_touching == 1 && streq(s->initial.touching[0], "seat") &&
             s->initial.n_coords == 3 && !s->initial.coords[1].value && !s->initial.coords[1].rate &&
             !s->initial.coords[2].value && streq(s->initial.coords[2].rate, "0.5"),
         "all: initial lists and coordinates with absent value/rate NULL");

  tap_ok(mbd_spec_set_param(s, "gamma", "0.0123", &e) == MBD_OK && streq(s->params[1].value, "0.0123") &&
             streq(s->params[0].value, "9.81"),
         "set_param replaces the value of gamma only");
  tap_ok(mbd_spec_set_param(s, "zeta", "1", &e) == MBD_ENAME && e.code == MBD_ENAME &&
             strstr(e.msg, "no parameter named 'zeta'"),
         "set_param of an unknown name: ENAME (%s)", e.msg);
  mbd_alloc_fail_after(1, 0);
  tap_ok(mbd_spec_set_param(s, "g", "9.80665", &e) == MBD_ENOMEM && streq(s->params[0].value, "9.81"),
         "set_param out of memory: ENOMEM, old value kept");
  mbd_alloc_fail_after(0, 0);
  mbd_spec_free(s);
}

/* ---- bad files ---- */

typedef struct bad_case {
  const char *file;
  int code;
  long line;
  const char *element;   /* must appear in the message */
  const char *what;      /* and this */
} bad_case;

static const bad_case bad_cases[] = {
  {"bad-unclosed.xml", MBD_EXML, 8, "body", "line 5"},
  {"bad-unknown-element.xml", MBD_ESCHEMA, 7, "element spoke", "not allowed in body"},
  {"bad-unknown-attr.xml", MBD_ESCHEMA, 7, "element contact", "unknown attribute colour"},
  {"bad-missing-attr.xml", MBD_ESCHEMA, 7, "element contact", "missing attribute radius"},
  {"bad-nesting.xml", MBD_ESCHEMA, 7, "element joint", "not allowed in model"},
  {"bad-vector-three.xml", MBD_ESCHEMA, 6, "element joint", "got 3"},
  {"bad-vector-empty.xml", MBD_ESCHEMA, 8, "element inertial", "com is empty"},
  {"bad-vector-comma.xml", MBD_ESCHEMA, 5, "element body", "empty component"},
  {"bad-vector-commas.xml", MBD_ESCHEMA, 6, "element mass", "2 commas"},
  {"bad-vector-paren.xml", MBD_ESCHEMA, 6, "element contact", "unbalanced"},
  {"bad-stop-both.xml", MBD_ESCHEMA, 7, "element stop", "exactly one of"},
  {"bad-stop-none.xml", MBD_ESCHEMA, 7, "element stop", "exactly one of"},
  {"bad-slide-noaxis.xml", MBD_ESCHEMA, 6, "element joint", "missing attribute axis"},
  {"bad-hinge-axis.xml", MBD_ESCHEMA, 6, "element joint", "axis is not allowed"},
  {"bad-joint-type.xml", MBD_ESCHEMA, 6, "element joint", "\"ball\""},
  {"bad-two-inertials.xml", MBD_ESCHEMA, 8, "element inertial", "second inertial"},
  {"bad-two-worlds.xml", MBD_ESCHEMA, 5, "element world", "second world"},
  {"bad-no-world.xml", MBD_ESCHEMA, 2, "element model", "missing element world"},
  {"bad-two-sections.xml", MBD_ESCHEMA, 6, "element section", "second section"},
  {"bad-primes.xml", MBD_ESCHEMA, 5, "element section", "q''"},
  {"bad-liftoff.xml", MBD_ESCHEMA, 6, "element contact", "\"stick\""},
  {"bad-liftoff-hold.xml", MBD_ESCHEMA, 6, "element contact", "liftoff=\"hold\" (a latch) is for a <stop>"},
  {"bad-shape.xml", MBD_ESCHEMA, 6, "element contact", "\"box\""},
  {"bad-empty-attr.xml", MBD_ESCHEMA, 5, "element guard", "when is empty"},
  {"bad-text.xml", MBD_ESCHEMA, 5, "element fail", "text"},
  {"bad-namespace.xml", MBD_ESCHEMA, 5, "element x:body", "namespace"},
  {"bad-swap-attr.xml", MBD_ESCHEMA, 6, "element swap", "missing attribute b"},
  {"bad-initial-child.xml", MBD_ESCHEMA, 7, "element param", "not allowed in initial"},
  {"bad-root.xml", MBD_ESCHEMA, 2, "element walker", "root element must be model"},
  {"bad-entity-undeclared.xml", MBD_EXML, 5, "lol", "not defined"},
  {"bad-empty.xml", MBD_EXML, 1, NULL, "empty"},
  {"bad-laughs.xml", MBD_EXML, 2, NULL, "DOCTYPE/entities are not allowed"},
};

static void test_bad_files(void)
{
  size_t i;
  for (i = 0; i < sizeof bad_cases / sizeof *bad_cases; i++) {
    const bad_case *b = &bad_cases[i];
    mbd_err e;
    char file[4096];
    mbd_spec *s;
    snprintf(file, sizeof file, "%s", fixture(b->file));
    s = mbd_xml_load(file, &e);
    check_err(b->file, s, &e, b->code, file, b->line, b->element);
    tap_ok(strstr(e.msg, b->what) != NULL, "%s: message says \"%s\"", b->file, b->what);
  }
}

/* External entities are never read: a marker file's content must not appear
 * in the error, and both the internal-subset SYSTEM entity and an external
 * DTD are refused. */
static void test_entities(void)
{
  static const char marker[] = "MBD-MARKER-7f3a91c2";
  const char *marker_path = "/tmp/mbd_test_xml_marker.txt";
  const char *files[] = {"bad-xxe.xml", "bad-xxe-external.xml"};
  double t0, dt;
  mbd_err e;
  mbd_spec *s;
  size_t i;
  tap_ok(write_file(marker_path, marker, strlen(marker)) == 0, "marker file written");
  for (i = 0; i < 2; i++) {
    char file[4096];
    snprintf(file, sizeof file, "%s", fixture(files[i]));
    s = mbd_xml_load(file, &e);
    check_err(files[i], s, &e, MBD_EXML, file, 2, "DOCTYPE/entities are not allowed");
    tap_ok(!strstr(e.msg, marker) && !strstr(e.msg, "MBD-MARKER"),
           "%s: the marker file's content appears nowhere", files[i]);
  }
  unlink(marker_path);

  t0 = now();
  s = mbd_xml_load(fixture("bad-laughs.xml"), &e);
  dt = now() - t0;
  tap_ok(!s && e.code == MBD_EXML, "billion laughs refused (in %.3f ms, never expanded)", 1e3 * dt);
}

static void test_io_and_limits(void)
{
  mbd_err e;
  mbd_spec *s;
  char *big, *p;
  const char *path;
  size_t len = (size_t)MBD_XML_MAX_BYTES, head;
  static const char doc[] = "<model name=\"m\"><world gravity=\"9.81\" slope=\"0.01\"/>\n";
  static const char tail[] = "</model>\n";
  static const char small[] = "<model name=\"m\"><world gravity=\"9.81\" slope=\"0.01\"/></model>";

  path = "/nonexistent/dir/model.xml";
  s = mbd_xml_load(path, &e);
  tap_ok(!s && e.code == MBD_EIO && strstr(e.msg, path) && strstr(e.msg, "cannot open") &&
             strstr(e.msg, strerror(ENOENT)),
         "nonexistent file: EIO (%s)", e.msg);
  snprintf(path_buf, sizeof path_buf, "%s/tests/xml", getenv("MBD_SRCDIR") ? getenv("MBD_SRCDIR") : MBD_SRCDIR);
  s = mbd_xml_load(path_buf, &e);
  tap_ok(!s && (e.code == MBD_EIO || e.code == MBD_EXML) && strstr(e.msg, "tests/xml"),
         "a directory: refused (%s)", e.msg);

  /* exactly at the limit (a valid document padded with white space) loads;
   * one byte more is refused before parsing */
  big = malloc(len + 1);
  if (!tap_ok(big != NULL, "allocated %zu bytes for the size tests", len + 1)) return;
  /* (inside the root element: libxml2 refuses 10 MB of text or comment in
   * one node, or after the root element, with "Huge input lookup") */
  head = strlen(doc);
  memcpy(big, doc, head);
  for (p = big + head; p + 1024 <= big + len + 1; p += 1024) {
    memcpy(p, "<!--", 4);
    memset(p + 4, '-' + 1, 1024 - 8);
    memcpy(p + 1020, "-->\n", 4);
  }
  memset(p, ' ', (size_t)(big + len + 1 - p));
  memcpy(big + len - strlen(tail), tail, strlen(tail));   /* the last byte is '\n' */
  path = tmp_path("big.xml");
  tap_ok(write_file(path, big, len) == 0, "wrote a file of exactly %zu bytes", len);
  s = mbd_xml_load(path, &e);
  tap_ok(s != NULL && streq(s->name, "m"), "file at the size limit loads (%s)", s ? "ok" : e.msg);
  mbd_spec_free(s);
  tap_ok(write_file(path, big, len + 1) == 0, "wrote a file of %zu bytes", len + 1);
  s = mbd_xml_load(path, &e);
  tap_ok(!s && e.code == MBD_ELIMIT && strstr(e.msg, "file too large") && strstr(e.msg, path),
         "file over the size limit: ELIMIT (%s)", e.msg);
  s = mbd_xml_load_memory(big, len + 1, "big.xml", &e);
  tap_ok(!s && e.code == MBD_ELIMIT && strstr(e.msg, "big.xml: file too large"),
         "buffer over the size limit: ELIMIT");
  unlink(path);

  /* non-UTF-8 garbage */
  for (p = big; p < big + 4096; p++) *p = (char)(0x80 + ((p - big) * 37) % 0x7f);
  memcpy(big, "<model name=\"", 13);
  s = mbd_xml_load_memory(big, 4096, "garbage.bin", &e);
  tap_ok(!s && e.code == MBD_EXML && strstr(e.msg, "garbage.bin:1:") && strstr(e.msg, "UTF-8"),
         "non-UTF-8 bytes: EXML (%s)", e.msg);
  free(big);

  s = mbd_xml_load_memory(NULL, 0, NULL, &e);
  tap_ok(!s && e.code == MBD_EXML && strstr(e.msg, "<memory>:1:"), "empty buffer: EXML (%s)", e.msg);
  s = mbd_xml_load_memory(NULL, 5, "x", &e);
  tap_ok(!s && e.code == MBD_EINVAL, "NULL buffer with a length: EINVAL");
  s = mbd_xml_load_memory(small, strlen(small), NULL, NULL);
  tap_ok(s && streq(s->file, "<memory>") && s->world_loc.file == s->file && s->world_loc.line == 1,
         "load from memory without err, default name <memory>");
  mbd_spec_free(s);
  s = mbd_xml_load_memory("<model/>", 8, "n.xml", NULL);
  tap_ok(!s, "a failing load with err == NULL returns NULL");

  /* a raw '<' inside an attribute value: named at the element that holds
   * it (not at the open parent, <model>), on the line of the '<' */
  static const char lt[] = "<model name=\"m\">\n  <param name=\"a\" value=\"1\"/>\n"
                           "  <fail name=\"low\"\n    when=\"yh < 0.2\"/>\n</model>\n";
  s = mbd_xml_load_memory(lt, strlen(lt), "lt.xml", &e);
  tap_ok(!s && e.code == MBD_EXML && strstr(e.msg, "lt.xml:4: element fail: malformed XML: ") &&
             strstr(e.msg, "'<'"),
         "raw '<' in an attribute: at the element that holds it (%s)", e.msg);
  static const char lt2[] = "<model name=\"m\"><param name=\"a\" value=\"1\"/>"
                            "<param name=\"b\" value=\"1\" desc=\"a<b\"/></model>";
  s = mbd_xml_load_memory(lt2, strlen(lt2), "lt2.xml", &e);
  tap_ok(!s && e.code == MBD_EXML && strstr(e.msg, "lt2.xml:1: element param: "),
         "raw '<' before a name in an attribute: still its element (%s)", e.msg);
}

/* a generated document: `n` nested bodies, or `n` params */
static char *gen_nested(int n)
{
  size_t cap = 200 + (size_t)n * 60, len = 0;
  char *b = malloc(cap);
  int i;
  if (!b) return NULL;
  len += (size_t)sprintf(b + len, "<model name=\"deep\">\n<world gravity=\"g\" slope=\"s\"/>\n");
  for (i = 0; i < n; i++) len += (size_t)sprintf(b + len, "<body name=\"b%d\">\n", i);
  for (i = 0; i < n; i++) len += (size_t)sprintf(b + len, "</body>\n");
  sprintf(b + len, "</model>\n");
  return b;
}

static void test_generated(void)
{
  mbd_err e;
  mbd_spec *s;
  char *b;
  size_t cap, len, i;
  int n = MBD_XML_MAX_ITEMS;

  b = gen_nested(MBD_XML_MAX_DEPTH);
  s = b ? mbd_xml_load_memory(b, strlen(b), "deep.xml", &e) : NULL;
  tap_ok(s && s->n_bodies == MBD_XML_MAX_DEPTH && s->bodies[MBD_XML_MAX_DEPTH - 1].parent == MBD_XML_MAX_DEPTH - 2,
         "%d nested bodies load, the last one's parent is %d", MBD_XML_MAX_DEPTH, MBD_XML_MAX_DEPTH - 2);
  mbd_spec_free(s);
  free(b);
  b = gen_nested(MBD_XML_MAX_DEPTH + 1);
  s = b ? mbd_xml_load_memory(b, strlen(b), "deep.xml", &e) : NULL;
  check_err("nesting too deep: ELIMIT at the 65th body", s, &e, MBD_ELIMIT, "deep.xml",
            2 + MBD_XML_MAX_DEPTH + 1, "element body");
  free(b);

  /* item counts: MAX params load, MAX + 1 are refused at the extra one */
  cap = 200 + (size_t)(n + 1) * 48;
  b = malloc(cap);
  if (!tap_ok(b != NULL, "allocated the generated document")) return;
  len = (size_t)sprintf(b, "<model name=\"many\">\n<world gravity=\"g\" slope=\"s\"/>\n");
  for (i = 0; i < (size_t)n; i++) len += (size_t)sprintf(b + len, "<param name=\"p%zu\" value=\"%zu.5\"/>\n", i, i);
  sprintf(b + len, "</model>\n");
  s = mbd_xml_load_memory(b, strlen(b), "many.xml", &e);
  tap_ok(s && s->n_params == (size_t)n && streq(s->params[n - 1].value, "9999.5") &&
             s->params[n - 1].loc.line == n + 2,
         "%d params load (the last on line %d)", n, n + 2);
  mbd_spec_free(s);
  len += (size_t)sprintf(b + len, "<param name=\"extra\" value=\"1\"/>\n");
  sprintf(b + len, "</model>\n");
  s = mbd_xml_load_memory(b, strlen(b), "many.xml", &e);
  check_err("too many params: ELIMIT at the extra one", s, &e, MBD_ELIMIT, "many.xml", n + 3,
            "element param");
  free(b);

  /* a name list over the limit */
  cap = 200 + (size_t)(n + 1) * 8;
  b = malloc(cap);
  if (!tap_ok(b != NULL, "allocated the generated list")) return;
  len = (size_t)sprintf(b, "<model name=\"m\">\n<world gravity=\"g\" slope=\"s\"/>\n<initial active=\"");
  for (i = 0; i <= (size_t)n; i++) len += (size_t)sprintf(b + len, "c%zu ", i);
  sprintf(b + len, "\"/>\n</model>\n");
  s = mbd_xml_load_memory(b, strlen(b), "list.xml", &e);
  check_err("a list of more than MAX names: ELIMIT", s, &e, MBD_ELIMIT, "list.xml", 3, "element initial");
  free(b);

  /* line numbers beyond 65535 are exact */
  cap = 70200;
  b = malloc(cap);
  if (!tap_ok(b != NULL, "allocated the long document")) return;
  len = (size_t)sprintf(b, "<model name=\"m\">\n<world gravity=\"g\" slope=\"s\"/>\n");
  memset(b + len, '\n', 70000);
  len += 70000;
  sprintf(b + len, "<wheel/>\n</model>\n");
  s = mbd_xml_load_memory(b, strlen(b), "long.xml", &e);
  check_err("an error on line 70003 is reported there", s, &e, MBD_ESCHEMA, "long.xml", 70003,
            "element wheel");
  free(b);
}

/* Every allocation failure while loading all.xml: ENOMEM with the file name,
 * nothing leaked (ASan), and finally success with the same content. */
static void test_alloc_failures(void)
{
  mbd_err e;
  mbd_spec *s = NULL;
  long n, failures = 0, bad = 0;
  char file[4096];
  snprintf(file, sizeof file, "%s", fixture("all.xml"));
  for (n = 1; n < 100000; n++) {
    mbd_alloc_fail_after(n, 1);
    s = mbd_xml_load(file, &e);
    mbd_alloc_fail_after(0, 0);
    if (s) break;
    failures++;
    if (e.code != MBD_ENOMEM || !strstr(e.msg, "all.xml") || !strstr(e.msg, "out of memory")) {
      if (!bad) tap_diag("allocation %ld: code %d, %s", n, e.code, e.msg);
      bad++;
    }
  }
  tap_ok(s != NULL && failures > 50, "all.xml loads once allocations succeed (after %ld failures)",
         failures);
  tap_ok(bad == 0, "every allocation failure gave ENOMEM naming the file (%ld did not)", bad);
  tap_ok(s && s->n_contacts == 4 && streq(s->contacts[3].name, "seat") && s->initial.n_coords == 3,
         "the spec after the failures is complete");
  mbd_spec_free(s);
}

/* The cache of read model files (libmbd/xml/spec_cache.h): off in the
 * library unless $MBD_SPEC_CACHE=on (or a program turns it on); when on, the
 * second load is the stored spec, which frees cleanly and names this load's
 * file. */
static int count_specs(const char *dir)
{
  char cmd[4400];
  FILE *p;
  int n = -1;
  snprintf(cmd, sizeof cmd, "ls '%s/libmbd' 2>/dev/null | grep -c '\\.spec$'", dir);
  if ((p = popen(cmd, "r"))) {
    if (fscanf(p, "%d", &n) != 1) n = -1;
    pclose(p);
  }
  return n;
}

static void test_spec_cache(void)
{
  char path[4096], dir[4096], copy[4200];
  const char *old = getenv("XDG_CACHE_HOME");
  char *saved = old ? strdup(old) : NULL;
  mbd_err err;
  mbd_spec *a, *b;
  FILE *in, *out;
  int c;
  snprintf(path, sizeof path, "%s/models/compass.xml", MBD_SRCDIR);
  snprintf(dir, sizeof dir, "%s", tmp_path("xdg-spec"));
  snprintf(copy, sizeof copy, "%s", tmp_path("copy.xml"));
  if ((in = fopen(path, "rb")) && (out = fopen(copy, "wb"))) {
    while ((c = getc(in)) != EOF) putc(c, out);
    fclose(out);
  }
  if (in) fclose(in);
  setenv("XDG_CACHE_HOME", dir, 1);
  unsetenv("MBD_SPEC_CACHE");
  a = mbd_xml_load(path, &err);
  b = mbd_xml_load(path, &err);
  tap_ok(a && b && count_specs(dir) <= 0, "spec cache: off in the library by default (no entry)");
  mbd_spec_free(a);
  mbd_spec_free(b);
  setenv("MBD_SPEC_CACHE", "on", 1);
  a = mbd_xml_load(path, &err);
  b = mbd_xml_load(copy, &err);
  tap_ok(a && b && count_specs(dir) == 1 && !strcmp(b->file, copy) &&
         b->n_params == a->n_params && b->n_contacts == a->n_contacts &&
         b->contacts[0].loc.file == b->file && b->contacts[0].loc.line == a->contacts[0].loc.line &&
         !strcmp(b->contacts[0].loc.element, a->contacts[0].loc.element) &&
         !strcmp(b->params[0].value, a->params[0].value),
         "spec cache: MBD_SPEC_CACHE=on stores one entry; the same bytes elsewhere load from it, "
         "naming their own file");
  mbd_spec_free(a);
  mbd_spec_free(b);
  unsetenv("MBD_SPEC_CACHE");
  if (saved) setenv("XDG_CACHE_HOME", saved, 1);
  else unsetenv("XDG_CACHE_HOME");
  free(saved);
  unlink(copy);
  snprintf(copy, sizeof copy, "rm -rf '%s'", dir);
  if (system(copy) != 0) tap_diag("could not remove %s", dir);
}

int main(void)
{
  int saved = dup(2);
  const char *errpath = tmp_path("stderr.txt");
  FILE *f;
  long size = -1;

  /* the library must print nothing: collect stderr while it runs */
  fflush(stderr);
  f = fopen(errpath, "w+");
  if (f && saved >= 0) dup2(fileno(f), 2);

  test_compass();
  test_all();
  test_bad_files();
  test_entities();
  test_io_and_limits();
  test_generated();
  test_alloc_failures();
  test_spec_cache();

  fflush(stderr);
  if (f && saved >= 0) {
    dup2(saved, 2);
    close(saved);
    fseek(f, 0, SEEK_END);
    size = ftell(f);
  }
  if (f) fclose(f);
  unlink(errpath);
  tap_ok(size == 0, "the library wrote nothing to stderr (%ld bytes)", size);
  return tap_done();
}
