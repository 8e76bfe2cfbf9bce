/* libmbd/xml/load.c — model file (XML) -> mbd_spec.
 *
 * The only file in libmbd that includes libxml2.  A load runs in five stages:
 *   1. parse (no network, no DTD loading, no entity substitution; a DOCTYPE
 *      stops the parser as soon as it is seen, so no entity declaration is
 *      ever processed);
 *   2. refuse DOCTYPEs and entity references, enforce the nesting and count
 *      limits (before the schema, so huge documents are refused cheaply);
 *   3. validate against the RelaxNG schema compiled in from models/mbd.rng;
 *   4. walk the tree into the spec with the checks the schema cannot express
 *      (vector syntax, lists);
 *   5. if the schema rejected the document, the walk of stage 4 is run anyway
 *      to diagnose it: libxml2's RelaxNG messages are vague ("failed to
 *      validate attributes") and often name the parent of the culprit, while
 *      the walk names the attribute or element.  The schema stays the
 *      authority: its own message is used when the walk finds nothing.
 * libxml2 never prints: every error goes to a per-load structured handler
 * that keeps the first one, and the thread's global handlers are restored
 * before returning. */
#include "libmbd/xml/xml.h"

#include <dlfcn.h>
#include <errno.h>
#include <pthread.h>
#include <stddef.h>
#include <stdlib.h>
#include <stdarg.h>
#include <stdio.h>
#include <string.h>

#include <libxml/globals.h>
#include <libxml/parser.h>
#include <libxml/relaxng.h>
#include <libxml/SAX2.h>
#include <libxml/tree.h>
#include <libxml/xmlerror.h>

#include "config.h"
#include "libmbd/util/alloc.h"
#include "libmbd/xml/spec_cache.h"

/* libxml2 is opened on the first model file read (issue 16): a model found
 * in the cache of read files (spec_cache.c) needs none of libxml2, ICU,
 * libstdc++, zlib and liblzma, whose loading was a fifth of the time of
 * `mbd-run fixedpoint models/compass.xml`.  The library is configure's
 * XML2_SONAME or $MBD_LIBXML2; the macros below keep the calls as libxml2
 * spells them (the error-handler globals are macros over the __xml*
 * functions).  pthread_once: threads may read models at once. */
#ifndef MBD_XML2_SONAME
#define MBD_XML2_SONAME "libxml2.so.2"
#endif
#define LX_FUNCS(X)                                                                                \
  X(xmlInitParser) X(xmlSetStructuredErrorFunc) X(xmlSetGenericErrorFunc)                          \
  X(__xmlStructuredError) X(__xmlStructuredErrorContext) X(__xmlGenericError)                      \
  X(__xmlGenericErrorContext) X(xmlNewParserCtxt) X(xmlCtxtReadMemory) X(xmlFreeDoc)              \
  X(xmlFreeParserCtxt) X(xmlStopParser) X(xmlSAX2StartElementNs) X(xmlGetLineNo)                  \
  X(xmlDocGetRootElement) X(xmlRelaxNGNewMemParserCtxt) X(xmlRelaxNGSetParserStructuredErrors)    \
  X(xmlRelaxNGParse) X(xmlRelaxNGFreeParserCtxt) X(xmlRelaxNGNewValidCtxt)                        \
  X(xmlRelaxNGSetValidStructuredErrors) X(xmlRelaxNGValidateDoc) X(xmlRelaxNGFreeValidCtxt)       \
  X(xmlRelaxNGFree)
static struct {
#define LX_FIELD(f) __typeof__(f) *f;
  LX_FUNCS(LX_FIELD)
#undef LX_FIELD
} lx;
static pthread_once_t lx_once = PTHREAD_ONCE_INIT;
static int lx_ok;
static char lx_why[600];

static void lx_load(void)
{
  const char *name = getenv("MBD_LIBXML2");
  void *dl;
  if (!name || !*name) name = MBD_XML2_SONAME;
  /* RTLD_LOCAL: the table is the only way in */
  if (!(dl = dlopen(name, RTLD_NOW | RTLD_LOCAL))) {
    const char *why = dlerror();
    snprintf(lx_why, sizeof lx_why, "reading a model file needs the libxml2 library %s, which "
             "cannot be loaded (%s); on Debian: apt-get install libxml2", name,
             why ? why : "unknown reason");
    return;
  }
  /* POSIX: a dlsym result converts to a function pointer (memcpy spells it) */
#define LX_RESOLVE(f)                                                                              \
  {                                                                                                \
    void *p = dlsym(dl, #f);                                                                       \
    if (!p) {                                                                                      \
      snprintf(lx_why, sizeof lx_why, "the libxml2 library %s has no function %s", name, #f);     \
      dlclose(dl);                                                                                 \
      return;                                                                                      \
    }                                                                                              \
    memcpy(&lx.f, &p, sizeof p);                                                                   \
  }
  LX_FUNCS(LX_RESOLVE)
#undef LX_RESOLVE
  lx_ok = 1;
}

#define xmlInitParser (*lx.xmlInitParser)
#define xmlSetStructuredErrorFunc (*lx.xmlSetStructuredErrorFunc)
#define xmlSetGenericErrorFunc (*lx.xmlSetGenericErrorFunc)
#define __xmlStructuredError (*lx.__xmlStructuredError)
#define __xmlStructuredErrorContext (*lx.__xmlStructuredErrorContext)
#define __xmlGenericError (*lx.__xmlGenericError)
#define __xmlGenericErrorContext (*lx.__xmlGenericErrorContext)
#define xmlNewParserCtxt (*lx.xmlNewParserCtxt)
#define xmlCtxtReadMemory (*lx.xmlCtxtReadMemory)
#define xmlFreeDoc (*lx.xmlFreeDoc)
#define xmlFreeParserCtxt (*lx.xmlFreeParserCtxt)
#define xmlStopParser (*lx.xmlStopParser)
#define xmlSAX2StartElementNs (*lx.xmlSAX2StartElementNs)
#define xmlGetLineNo (*lx.xmlGetLineNo)
#define xmlDocGetRootElement (*lx.xmlDocGetRootElement)
#define xmlRelaxNGNewMemParserCtxt (*lx.xmlRelaxNGNewMemParserCtxt)
#define xmlRelaxNGSetParserStructuredErrors (*lx.xmlRelaxNGSetParserStructuredErrors)
#define xmlRelaxNGParse (*lx.xmlRelaxNGParse)
#define xmlRelaxNGFreeParserCtxt (*lx.xmlRelaxNGFreeParserCtxt)
#define xmlRelaxNGNewValidCtxt (*lx.xmlRelaxNGNewValidCtxt)
#define xmlRelaxNGSetValidStructuredErrors (*lx.xmlRelaxNGSetValidStructuredErrors)
#define xmlRelaxNGValidateDoc (*lx.xmlRelaxNGValidateDoc)
#define xmlRelaxNGFreeValidCtxt (*lx.xmlRelaxNGFreeValidCtxt)
#define xmlRelaxNGFree (*lx.xmlRelaxNGFree)

/* libmbd/xml/schema.c, generated from models/mbd.rng at build time */
extern const char mbd_xml_schema_rng[];
extern const size_t mbd_xml_schema_rng_len;

/* ---- the elements and their attributes (shared by prescan and walk) ---- */

enum {
  E_MODEL, E_PARAM, E_WORLD, E_BODY, E_JOINT, E_INERTIAL, E_MASS, E_CONTACT,
  E_STOP, E_SPRING, E_TORQUE, E_GUARD, E_FAIL, E_SECTION, E_SWAP, E_INITIAL,
  E_COORD, E_COUNT
};

#define MAX_ATTRS 7

typedef struct rule {
  const char *name;
  const char *req[MAX_ATTRS];   /* required attributes */
  const char *opt[MAX_ATTRS];   /* optional attributes */
} rule;

static const rule rules[E_COUNT] = {
  [E_MODEL]    = {"model",      {"name"},                        {0}},
  [E_PARAM]    = {"param",      {"name", "value"},               {"unit", "desc"}},
  [E_WORLD]    = {"world",      {"gravity", "slope"},            {"dim"}},
  [E_BODY]     = {"body",       {"name"},                        {"pos"}},
  [E_JOINT]    = {"joint",      {"name", "type"},                {"axis"}},
  [E_INERTIAL] = {"inertial",   {"mass", "inertia"},             {"name", "com"}},
  [E_MASS]     = {"mass",       {"mass"},                        {"name", "pos"}},
  [E_CONTACT]  = {"contact",    {"name", "shape", "center"},     {"liftoff", "rolling", "radius", "axis", "tube", "mu", "slide"}},
  [E_STOP]     = {"stop",       {"name", "joint"},               {"min", "max", "liftoff", "release"}},
  [E_SPRING]   = {"spring",     {"name", "stiffness"},           {"body1", "body2", "joint", "damping", "rest"}},
  [E_TORQUE]   = {"torque",     {"name", "body", "value"},       {"body1", "axis"}},
  [E_GUARD]    = {"guard",      {"contact", "when"},             {0}},
  [E_FAIL]     = {"fail",       {"name", "when"},                {0}},
  [E_SECTION]  = {"section",    {"after", "independent"},        {"guess", "negate"}},
  [E_SWAP]     = {"swap",       {"a", "b"},                      {0}},
  [E_INITIAL]  = {"initial",    {0},                             {"active", "touching"}},
  [E_COORD]    = {"coordinate", {"name"},                        {"value", "rate"}},
};

/* which elements may appear inside which (the schema says the same) */
static const char *const allowed_in[E_COUNT] = {
  [E_MODEL]   = "param, world, body, spring, torque, guard, fail, section, initial",
  [E_BODY]    = "joint, inertial, mass, contact, stop, body",
  [E_SECTION] = "swap",
  [E_INITIAL] = "coordinate",
};

static int kind_of(const xmlNode *n)
{
  int k;
  if (n->type != XML_ELEMENT_NODE || n->ns) return -1;
  for (k = 0; k < E_COUNT; k++)
    if (strcmp((const char *)n->name, rules[k].name) == 0) return k;
  return -1;
}

/* ---- the state of one load ---- */

typedef struct xml_first_error {   /* the first error libxml2 reported */
  int have;
  long line;
  char element[64];                /* "" when the error names no node */
  char msg[320];
} xml_first_error;

typedef struct loader {
  const char *name;                /* file name for messages */
  mbd_err *err;
  mbd_spec *s;
  xml_first_error xe;
  long doctype_line;               /* > 0: a DOCTYPE was seen there */
  size_t count[E_COUNT];           /* elements of each kind in the document */
  size_t i_contact, i_force, i_guard, i_fail, i_param;
  int n_world;
  int dim;                         /* <world dim>: components of a vector */
} loader;

/* The line of an element.  libxml2 keeps only 16 bits in node->line (and
 * guesses beyond that from neighbouring text) and records where the start
 * tag ends; on_start_element stores the line where it begins in the
 * application field _private. */
static long line_of(const xmlNode *n)
{
  if (n->type == XML_ELEMENT_NODE && n->_private) return (long)(ptrdiff_t)n->_private;
  return xmlGetLineNo(n);
}

static void take_error(xml_first_error *x, const xmlError *e)
{
  size_t n;
  const xmlNode *node;
  if (!e || x->have || e->level == XML_ERR_WARNING) return;
  x->have = 1;
  x->line = e->line;
  x->element[0] = '\0';
  node = (const xmlNode *)e->node;
  if (node && e->domain != XML_FROM_PARSER) {
    while (node && node->type != XML_ELEMENT_NODE) node = node->parent;
    if (node) {
      x->line = line_of(node);
      snprintf(x->element, sizeof x->element, "%s", (const char *)node->name);
    }
  }
  snprintf(x->msg, sizeof x->msg, "%s", e->message ? e->message : "unknown libxml2 error");
  /* one line, no trailing white space */
  for (n = 0; x->msg[n]; n++)
    if (x->msg[n] == '\n' || x->msg[n] == '\r' || x->msg[n] == '\t') x->msg[n] = ' ';
  while (n > 0 && x->msg[n - 1] == ' ') x->msg[--n] = '\0';
}

static void on_error(void *data, xmlErrorPtr e) { take_error(data, e); }

static void on_parser_error(void *ctx, xmlErrorPtr e)
{
  xmlParserCtxtPtr ctxt = ctx;
  loader *ld = ctxt->_private;
  int had = ld->xe.have;
  take_error(&ld->xe, e);
  if (had || !ld->xe.have || ld->xe.element[0]) return;
  /* a well-formedness error: name the element being read — the tag that
   * begins at the last '<' before the error, else the open element */
  if (ctxt->input && ctxt->input->base && ctxt->input->cur) {
    const xmlChar *b = ctxt->input->base, *p = ctxt->input->cur;
    const xmlChar *stop = p - b > 4096 ? p - 4096 : b;
    while (p > stop && *p != '<') p--;
    /* a raw '<' inside an attribute value: that is the '<' found; the tag
     * of the element that holds the attribute begins at the one before */
    if (e && e->code == XML_ERR_LT_IN_ATTRIBUTE && *p == '<' && p > stop) {
      p--;
      while (p > stop && *p != '<') p--;
    }
    if (*p == '<') {
      size_t n = 0;
      p++;
      if (*p == '/') p++;
      while (n + 1 < sizeof ld->xe.element &&
             ((*p >= 'a' && *p <= 'z') || (*p >= 'A' && *p <= 'Z') || (*p >= '0' && *p <= '9') ||
              *p == '_' || *p == '-' || *p == '.' || *p == ':'))
        ld->xe.element[n++] = (char)*p++;
      ld->xe.element[n] = '\0';
    }
  }
  if (!ld->xe.element[0] && ctxt->name)
    snprintf(ld->xe.element, sizeof ld->xe.element, "%s", (const char *)ctxt->name);
}

static void on_generic(void *ctx, const char *msg, ...)
{
  (void)ctx;
  (void)msg;
}

/* SAX internalSubset: called when "<!DOCTYPE name ..." has been read and
 * before any declaration in it.  Stop right here. */
static void on_doctype(void *ctx, const xmlChar *name, const xmlChar *ext_id,
                       const xmlChar *sys_id)
{
  xmlParserCtxtPtr c = ctx;
  loader *ld = c->_private;
  (void)name;
  (void)ext_id;
  (void)sys_id;
  ld->doctype_line = c->input ? c->input->line : 1;
  if (ld->doctype_line <= 0) ld->doctype_line = 1;
  xmlStopParser(c);
}

/* The line of the '<' that opened the element whose start tag was just read
 * (libxml2 itself records the line of the tag's end).  Attribute values
 * cannot contain '<', so it is the last one before the cursor. */
static long tag_start_line(const xmlParserCtxt *c)
{
  const xmlChar *p = c->input->cur, *base = c->input->base;
  long line = c->input->line;
  if (!p || !base) return line;
  while (p > base && *p != '<')
    if (*--p == '\n') line--;
  return *p == '<' && line > 0 ? line : c->input->line;
}

/* SAX startElementNs: the default, then the exact line of the element */
static void on_start_element(void *ctx, const xmlChar *localname, const xmlChar *prefix,
                             const xmlChar *uri, int nb_namespaces, const xmlChar **namespaces,
                             int nb_attributes, int nb_defaulted, const xmlChar **attributes)
{
  xmlParserCtxtPtr c = ctx;
  xmlSAX2StartElementNs(ctx, localname, prefix, uri, nb_namespaces, namespaces, nb_attributes,
                        nb_defaulted, attributes);
  if (c->node && c->input && c->input->line > 0)
    c->node->_private = (void *)(ptrdiff_t)tag_start_line(c);
}

/* "file:line: element NAME: what" */
#if defined(__GNUC__)
__attribute__((format(printf, 4, 5)))
#endif
static int fail(loader *ld, const xmlNode *n, int code, const char *fmt, ...)
{
  char what[MBD_ERR_MSG_SIZE];
  va_list ap;
  va_start(ap, fmt);
  vsnprintf(what, sizeof what, fmt, ap);
  va_end(ap);
  if (n)
    return mbd_err_set(ld->err, code, "%s:%ld: element %s%s%s: %s", ld->name,
                       line_of(n), n->ns && n->ns->prefix ? (const char *)n->ns->prefix : "",
                       n->ns && n->ns->prefix ? ":" : "", (const char *)n->name, what);
  return mbd_err_set(ld->err, code, "%s: %s", ld->name, what);
}

static int nomem(loader *ld, const xmlNode *n)
{
  return fail(ld, n, MBD_ENOMEM, "out of memory");
}

static int is_space(char c)
{
  return c == ' ' || c == '\t' || c == '\r' || c == '\n';
}

/* ---- stage 2: DOCTYPE/entities, depth and count limits ---- */

static int refuse_entities(loader *ld, long line)
{
  return mbd_err_set(ld->err, MBD_EXML, "%s:%ld: DOCTYPE/entities are not allowed",
                     ld->name, line > 0 ? line : 1);
}

static int prescan_node(loader *ld, const xmlNode *n, int *depth)
{
  const xmlAttr *a;
  const xmlNode *c;
  int k = kind_of(n);
  for (a = n->properties; a; a = a->next) {
    for (c = a->children; c; c = c->next)
      if (c->type != XML_TEXT_NODE) return refuse_entities(ld, line_of(n));
    if (a->children && a->children->next)   /* attr_text reads one node */
      return fail(ld, n, MBD_EXML, "attribute %s: unexpected value structure",
                  (const char *)a->name);
  }
  if (k < 0) return 0;
  if (++ld->count[k] > MBD_XML_MAX_ITEMS)
    return fail(ld, n, MBD_ELIMIT, "more than %d %s elements", MBD_XML_MAX_ITEMS,
                rules[k].name);
  if (k == E_BODY && ++*depth > MBD_XML_MAX_DEPTH)
    return fail(ld, n, MBD_ELIMIT, "bodies nested deeper than %d", MBD_XML_MAX_DEPTH);
  return 0;
}

/* Iterative pre-order traversal: no recursion on untrusted depth. */
static int prescan(loader *ld, xmlDoc *doc)
{
  xmlNode *root = xmlDocGetRootElement(doc), *n;
  int depth = 0, rc;
  if (doc->intSubset || doc->extSubset) return refuse_entities(ld, 1);
  for (n = doc->children; n; n = n->next)
    if (n->type == XML_DTD_NODE || n->type == XML_ENTITY_DECL ||
        n->type == XML_ENTITY_REF_NODE)
      return refuse_entities(ld, line_of(n));
  if (!root) return fail(ld, NULL, MBD_EXML, "no root element");
  n = root;
  while (n) {
    if (n->type == XML_ENTITY_REF_NODE || n->type == XML_ENTITY_NODE ||
        n->type == XML_ENTITY_DECL || n->type == XML_DTD_NODE)
      return refuse_entities(ld, line_of(n->parent ? n->parent : n));
    if (n->type == XML_ELEMENT_NODE) {
      if ((rc = prescan_node(ld, n, &depth)) != 0) return rc;
      if (n->children) {
        n = n->children;
        continue;
      }
      if (kind_of(n) == E_BODY) depth--;
    }
    while (n != root && !n->next) {
      n = n->parent;
      if (kind_of(n) == E_BODY) depth--;
    }
    n = n == root ? NULL : n->next;
  }
  return 0;
}

/* ---- stage 4: the walk ---- */

static const xmlAttr *find_attr(const xmlNode *n, const char *name)
{
  const xmlAttr *a;
  for (a = n->properties; a; a = a->next)
    if (!a->ns && strcmp((const char *)a->name, name) == 0) return a;
  return NULL;
}

/* The attribute's text (entity references were refused by the prescan, so
 * the value is at most one text node). */
static const char *attr_text(const xmlAttr *a)
{
  if (!a || !a->children || !a->children->content) return "";
  return (const char *)a->children->content;
}

static int in_list(const char *const *list, const char *name)
{
  int i;
  for (i = 0; i < MAX_ATTRS && list[i]; i++)
    if (strcmp(list[i], name) == 0) return 1;
  return 0;
}

static int blank(const char *t)
{
  while (*t && is_space(*t)) t++;
  return *t == '\0';
}

static int blank_range(const char *b, const char *e)
{
  while (b < e && is_space(*b)) b++;
  return b == e;
}

/* Unknown, missing and empty attributes, in that order. */
static int check_attrs(loader *ld, const xmlNode *n, int k)
{
  const rule *r = &rules[k];
  const xmlAttr *a;
  int i;
  for (a = n->properties; a; a = a->next) {
    if (a->ns)
      return fail(ld, n, MBD_ESCHEMA, "unknown attribute %s:%s",
                  a->ns->prefix ? (const char *)a->ns->prefix : "", (const char *)a->name);
    if (!in_list(r->req, (const char *)a->name) && !in_list(r->opt, (const char *)a->name))
      return fail(ld, n, MBD_ESCHEMA, "unknown attribute %s", (const char *)a->name);
  }
  for (i = 0; i < MAX_ATTRS && r->req[i]; i++)
    if (!find_attr(n, r->req[i]))
      return fail(ld, n, MBD_ESCHEMA, "missing attribute %s", r->req[i]);
  for (a = n->properties; a; a = a->next) {
    const char *an = (const char *)a->name;
    if (k == E_PARAM && (strcmp(an, "unit") == 0 || strcmp(an, "desc") == 0)) continue;
    if (blank(attr_text(a))) return fail(ld, n, MBD_ESCHEMA, "attribute %s is empty", an);
  }
  return 0;
}

/* Copy [b, e) without surrounding white space into *out. */
static int dup_trim(loader *ld, const xmlNode *n, const char *b, const char *e, char **out)
{
  while (b < e && is_space(*b)) b++;
  while (e > b && is_space(e[-1])) e--;
  *out = mbd_strndup(b, (size_t)(e - b));
  return *out ? 0 : nomem(ld, n);
}

/* Attribute `name` trimmed into *out; absent -> *out = NULL (or `dflt`). */
static int get(loader *ld, const xmlNode *n, const char *name, const char *dflt, char **out)
{
  const xmlAttr *a = find_attr(n, name);
  const char *t;
  *out = NULL;
  if (!a) {
    if (!dflt) return 0;
    t = dflt;
  } else {
    t = attr_text(a);
  }
  return dup_trim(ld, n, t, t + strlen(t), out);
}

/* Split t into components at the commas at parenthesis depth 0, or (without
 * such a comma) at white space at depth 0: *parts is their number, the first
 * `max` are [b[i], e[i]).  Unbalanced parentheses and (with commas) an empty
 * component are errors; *commas is the number of such commas. */
static int split_list(loader *ld, const xmlNode *n, const char *name, const char *t, int max,
                      const char **b, const char **e, int *parts, int *commas)
{
  const char *p, *s;
  int depth = 0;
  *parts = 0;
  *commas = 0;
  for (p = t; *p; p++) {
    if (*p == '(') depth++;
    else if (*p == ')' && --depth < 0) break;
    else if (*p == ',' && depth == 0) (*commas)++;
  }
  if (depth != 0)
    return fail(ld, n, MBD_ESCHEMA, "attribute %s: unbalanced parentheses in \"%s\"", name, t);
  if (*commas) {
    s = t;
    for (p = t;; p++) {
      if (*p == '(') depth++;
      else if (*p == ')') depth--;
      else if ((*p == ',' && depth == 0) || !*p) {
        if (blank_range(s, p))
          return fail(ld, n, MBD_ESCHEMA, "attribute %s: empty component in \"%s\"", name, t);
        if (*parts < max) {
          b[*parts] = s;
          e[*parts] = p;
        }
        (*parts)++;
        s = p + 1;
        if (!*p) break;
      }
    }
    return 0;
  }
  p = t;
  for (;;) {
    while (*p && is_space(*p)) p++;
    if (!*p) break;
    s = p;
    depth = 0;
    while (*p && (depth > 0 || !is_space(*p))) {
      if (*p == '(') depth++;
      else if (*p == ')') depth--;
      p++;
    }
    if (*parts < max) {
      b[*parts] = s;
      e[*parts] = p;
    }
    (*parts)++;
  }
  return 0;
}

/* A vector attribute: ld->dim components (two in a planar model, three in
 * a spatial one), split by split_list.  Absent: every component "0". */
static int get_vec(loader *ld, const xmlNode *n, const char *name, char *out[3])
{
  const xmlAttr *a = find_attr(n, name);
  const char *t, *b[3], *e[3];
  int parts, commas, rc, dim = ld->dim;
  if (!a) t = dim == 3 ? "0, 0, 0" : "0, 0";
  else t = attr_text(a);
  if ((rc = split_list(ld, n, name, t, 3, b, e, &parts, &commas)) != 0) return rc;
  if (parts != dim) {
    const char *hint = dim == 2 ? (parts == 3 ? " (a three-component vector needs a spatial model: "
                                                "<world ... dim=\"3\"/>)" : "")
                                : (parts == 2 ? " (the model is spatial, <world dim=\"3\">: every "
                                                "vector has x, y and z; a planar model omits dim)" : "");
    if (dim == 2 && commas > 1)
      return fail(ld, n, MBD_ESCHEMA,
                  "attribute %s: expected two components \"x, y\", got %d commas in \"%s\"%s",
                  name, commas, t, hint);
    if (dim == 2)
      return fail(ld, n, MBD_ESCHEMA,
                  "attribute %s: expected two components \"x, y\" or \"x y\", got %d in \"%s\"%s",
                  name, parts, t, hint);
    return fail(ld, n, MBD_ESCHEMA,
                "attribute %s: expected three components \"x, y, z\" or \"x y z\", got %d in \"%s\"%s",
                name, parts, t, hint);
  }
  for (int i = 0; i < dim; i++)
    if ((rc = dup_trim(ld, n, b[i], e[i], &out[i])) != 0) return rc;
  return 0;
}

/* The inertia of an <inertial>: one expression in a planar model; in a
 * spatial one three (principal moments along the body axes) or six
 * (Ixx Iyy Izz Ixy Ixz Iyz), split like a vector. */
static int get_inertia(loader *ld, const xmlNode *n, mbd_spec_mass *m)
{
  const char *t = attr_text(find_attr(n, "inertia")), *b[6], *e[6];
  int parts, commas, rc;
  if ((rc = get(ld, n, "inertia", NULL, &m->inertia)) != 0) return rc;
  if (ld->dim == 2) {
    m->n_inertia = 1;
    return get(ld, n, "inertia", NULL, &m->inertia_v[0]);
  }
  if ((rc = split_list(ld, n, "inertia", t, 6, b, e, &parts, &commas)) != 0) return rc;
  if (parts == 1)
    return fail(ld, n, MBD_ESCHEMA,
                "attribute inertia: a single value \"%s\" is ambiguous in a spatial model "
                "(<world dim=\"3\">): give the principal moments \"Ixx Iyy Izz\" or the six "
                "entries \"Ixx Iyy Izz Ixy Ixz Iyz\" of the tensor about the centre of mass", t);
  if (parts != 3 && parts != 6)
    return fail(ld, n, MBD_ESCHEMA,
                "attribute inertia: expected three values \"Ixx Iyy Izz\" or six \"Ixx Iyy Izz Ixy "
                "Ixz Iyz\" in a spatial model, got %d in \"%s\"", parts, t);
  m->n_inertia = parts;
  for (int i = 0; i < parts; i++)
    if ((rc = dup_trim(ld, n, b[i], e[i], &m->inertia_v[i])) != 0) return rc;
  return 0;
}

static int get_liftoff(loader *ld, const xmlNode *n, mbd_liftoff *out)
{
  const xmlAttr *a = find_attr(n, "liftoff");
  char *v;
  int rc;
  *out = MBD_LIFTOFF_RELEASE;
  if (!a) return 0;
  if ((rc = get(ld, n, "liftoff", NULL, &v)) != 0) return rc;
  if (strcmp(v, "fail") == 0) *out = MBD_LIFTOFF_FAIL;
  else if (strcmp(v, "hold") == 0) *out = MBD_LIFTOFF_HOLD;
  else if (strcmp(v, "release") != 0)
    rc = fail(ld, n, MBD_ESCHEMA, "attribute liftoff must be release, fail or hold, not \"%s\"", v);
  mbd_free(v);
  return rc;
}

/* White-space separated list; with `primes`, each name may end in one '. */
static int get_list(loader *ld, const xmlNode *n, const char *name, int primes,
                    size_t *count, char ***out)
{
  const char *t = attr_text(find_attr(n, name)), *p, *s;
  size_t k = 0, cap = 0;
  int rc;
  *count = 0;
  *out = NULL;
  if (!find_attr(n, name)) return 0;
  for (p = t; *p;) {
    while (*p && is_space(*p)) p++;
    if (!*p) break;
    s = p;
    while (*p && !is_space(*p)) p++;
    if (primes) {
      const char *q = memchr(s, '\'', (size_t)(p - s));
      if (q == s || (q && q != p - 1))
        return fail(ld, n, MBD_ESCHEMA,
                    "attribute %s: \"%.*s\" is not a name optionally followed by one '",
                    name, (int)(p - s), s);
    }
    cap++;
  }
  if (cap > MBD_XML_MAX_ITEMS)
    return fail(ld, n, MBD_ELIMIT, "attribute %s: more than %d names", name, MBD_XML_MAX_ITEMS);
  if (cap == 0) return 0;
  *out = mbd_calloc(cap, sizeof **out);
  if (!*out) return nomem(ld, n);
  for (p = t; *p;) {
    while (*p && is_space(*p)) p++;
    if (!*p) break;
    s = p;
    while (*p && !is_space(*p)) p++;
    *count = k + 1;
    if ((rc = dup_trim(ld, n, s, p, &(*out)[k++])) != 0) return rc;
  }
  return 0;
}

static mbd_loc loc_of(loader *ld, const xmlNode *n, int k)
{
  mbd_loc l;
  l.file = ld->s->file;
  l.line = (int)line_of(n);
  l.element = rules[k].name;
  return l;
}

/* Text other than white space, and nodes that cannot be here. */
static int check_other_child(loader *ld, const xmlNode *parent, const xmlNode *c)
{
  switch (c->type) {
  case XML_TEXT_NODE:
  case XML_CDATA_SECTION_NODE:
    if (c->content && !blank((const char *)c->content))
      return fail(ld, parent, MBD_ESCHEMA, "unexpected text content");
    return 0;
  case XML_COMMENT_NODE:
  case XML_PI_NODE:
    return 0;
  case XML_ENTITY_REF_NODE:
    return refuse_entities(ld, line_of(parent));
  default:
    return fail(ld, parent, MBD_ESCHEMA, "unexpected node of type %d", (int)c->type);
  }
}

static int unexpected(loader *ld, const xmlNode *c, int parent_kind)
{
  if (c->ns)
    return fail(ld, c, MBD_ESCHEMA, "namespaced elements are not allowed (in %s: %s)",
                rules[parent_kind].name, allowed_in[parent_kind]);
  return fail(ld, c, MBD_ESCHEMA, "not allowed in %s (allowed: %s)", rules[parent_kind].name,
              allowed_in[parent_kind] ? allowed_in[parent_kind] : "nothing");
}

/* Leaf elements may contain nothing but white space and comments. */
static int check_leaf(loader *ld, const xmlNode *n, int k)
{
  const xmlNode *c;
  int rc;
  for (c = n->children; c; c = c->next) {
    if (c->type == XML_ELEMENT_NODE)
      return fail(ld, c, MBD_ESCHEMA, "not allowed in %s (allowed: nothing)", rules[k].name);
    if ((rc = check_other_child(ld, n, c)) != 0) return rc;
  }
  return 0;
}

static int walk_joint(loader *ld, const xmlNode *n, mbd_spec_joint *j)
{
  const xmlAttr *axis = find_attr(n, "axis");
  char *type;
  int rc;
  j->loc = loc_of(ld, n, E_JOINT);
  if ((rc = get(ld, n, "name", NULL, &j->name)) != 0) return rc;
  if ((rc = get(ld, n, "type", NULL, &type)) != 0) return rc;
  if (strcmp(type, "hinge") == 0) {
    j->type = MBD_JOINT_HINGE;
    if (axis && ld->dim == 2)
      rc = fail(ld, n, MBD_ESCHEMA, "attribute axis is not allowed for a hinge in a planar model "
                                    "(every hinge turns about z; a spatial model, <world ... "
                                    "dim=\"3\"/>, takes a hinge axis)");
    else if (axis)
      rc = get_vec(ld, n, "axis", j->axis);
  } else if (strcmp(type, "slide") == 0) {
    j->type = MBD_JOINT_SLIDE;
    if (!axis) rc = fail(ld, n, MBD_ESCHEMA, "missing attribute axis (required for a slide)");
    else rc = get_vec(ld, n, "axis", j->axis);
  } else {
    rc = fail(ld, n, MBD_ESCHEMA, "attribute type must be hinge or slide, not \"%s\"", type);
  }
  mbd_free(type);
  return rc;
}

static int walk_mass(loader *ld, const xmlNode *n, int k, const mbd_spec_body *b,
                     mbd_spec_mass *m)
{
  int rc;
  m->loc = loc_of(ld, n, k);
  if ((rc = get(ld, n, "name", k == E_INERTIAL ? b->name : NULL, &m->name)) != 0) return rc;
  if ((rc = get(ld, n, "mass", NULL, &m->mass)) != 0) return rc;
  if (k == E_INERTIAL) {
    if ((rc = get_inertia(ld, n, m)) != 0) return rc;
    return get_vec(ld, n, "com", m->pos);
  }
  return get_vec(ld, n, "pos", m->pos);
}

static int walk_contact(loader *ld, const xmlNode *n, int k, int body)
{
  mbd_spec *s = ld->s;
  mbd_spec_contact *c;
  char *shape;
  int rc;
  if (ld->i_contact >= s->n_contacts) return nomem(ld, n);   /* cannot happen */
  c = &s->contacts[ld->i_contact++];
  c->loc = loc_of(ld, n, k);
  c->body = body;
  if ((rc = get(ld, n, "name", NULL, &c->name)) != 0) return rc;
  if ((rc = get_liftoff(ld, n, &c->liftoff)) != 0) return rc;
  if (k == E_CONTACT) {
    /* the shapes and the attributes each takes beside name, center and
     * liftoff: a circle (planar rolling) radius and rolling; the spatial
     * feet a disc/torus radius, axis and tube, a sphere radius, a point
     * nothing */
    static const struct {
      const char *name;
      mbd_contact_kind kind;
      int spatial;           /* 1: spatial models only */
      const char *attrs;     /* the shape's own attributes, " a b " */
      const char *required;
    } shapes[] = {
      {"circle", MBD_CONTACT_CIRCLE, 0, " radius rolling ", " radius "},
      {"disc", MBD_CONTACT_DISC, 1, " radius axis tube ", " radius axis "},
      {"sphere", MBD_CONTACT_SPHERE, 1, " radius ", " radius "},
      {"point", MBD_CONTACT_POINT, 1, " ", " "},
    };
    static const char *const own[] = {"radius", "rolling", "axis", "tube"};
    size_t sh = sizeof shapes / sizeof shapes[0];
    /* a latch holds a joint stop; a rolling foot that could pull on the
     * ground has no meaning in the hybrid simulation (it never lifts) */
    if (c->liftoff == MBD_LIFTOFF_HOLD)
      return fail(ld, n, MBD_ESCHEMA, "liftoff=\"hold\" (a latch) is for a <stop>; a contact "
                                      "takes liftoff=\"release\" or \"fail\"");
    if ((rc = get(ld, n, "shape", NULL, &shape)) != 0) return rc;
    for (size_t i = 0; i < sizeof shapes / sizeof shapes[0]; i++)
      if (strcmp(shape, shapes[i].name) == 0) sh = i;
    if (sh == sizeof shapes / sizeof shapes[0])
      rc = fail(ld, n, MBD_ESCHEMA, "attribute shape must be circle, disc, sphere or point, not \"%s\"",
                shape);
    else if (shapes[sh].spatial && ld->dim != 3)
      rc = fail(ld, n, MBD_ESCHEMA, "shape \"%s\" is for a spatial model (<world ... dim=\"3\"/>); "
                                    "a planar foot is a circle (radius 0: a point foot)", shape);
    mbd_free(shape);
    if (rc) return rc;
    c->kind = shapes[sh].kind;
    for (size_t i = 0; i < sizeof own / sizeof own[0]; i++) {
      char key[16];
      snprintf(key, sizeof key, " %s ", own[i]);
      int has = find_attr(n, own[i]) != NULL;
      if (has && !strstr(shapes[sh].attrs, key))
        return fail(ld, n, MBD_ESCHEMA, "attribute %s is not for a contact of shape %s", own[i],
                    shapes[sh].name);
      if (!has && strstr(shapes[sh].required, key))
        return fail(ld, n, MBD_ESCHEMA, "missing attribute %s (required for a contact of shape %s)",
                    own[i], shapes[sh].name);
    }
    if (find_attr(n, "rolling")) {
      char *v;
      if ((rc = get(ld, n, "rolling", NULL, &v)) != 0) return rc;
      if (strcmp(v, "velocity") == 0) c->rolling_velocity = 1;
      else if (strcmp(v, "position") != 0)
        rc = fail(ld, n, MBD_ESCHEMA, "attribute rolling must be position or velocity, not \"%s\"", v);
      mbd_free(v);
      if (rc) return rc;
    }
    if ((rc = get_vec(ld, n, "center", c->center)) != 0) return rc;
    if (find_attr(n, "axis") && (rc = get_vec(ld, n, "axis", c->axis)) != 0) return rc;
    if ((rc = get(ld, n, "tube", NULL, &c->tube)) != 0) return rc;
    if ((rc = get(ld, n, "mu", NULL, &c->mu)) != 0) return rc;
    if (find_attr(n, "slide")) {
      char *v;
      if ((rc = get(ld, n, "slide", NULL, &v)) != 0) return rc;
      if (strcmp(v, "coulomb") == 0) c->slide = 1;
      else if (strcmp(v, "slip") != 0)
        rc = fail(ld, n, MBD_ESCHEMA, "attribute slide must be coulomb or slip, not \"%s\"", v);
      mbd_free(v);
      if (rc) return rc;
      if (!c->mu)
        return fail(ld, n, MBD_ESCHEMA, "attribute slide needs mu (the friction coefficient it "
                                        "slides with)");
    }
    return get(ld, n, "radius", NULL, &c->radius);
  }
  c->kind = MBD_CONTACT_STOP;
  if (!find_attr(n, "min") == !find_attr(n, "max"))
    return fail(ld, n, MBD_ESCHEMA, "exactly one of the attributes min and max is required");
  if ((rc = get(ld, n, "joint", NULL, &c->joint)) != 0) return rc;
  if ((rc = get(ld, n, "min", NULL, &c->min)) != 0) return rc;
  if ((rc = get(ld, n, "release", NULL, &c->release)) != 0) return rc;
  if (c->release && c->liftoff != MBD_LIFTOFF_HOLD)
    return fail(ld, n, MBD_ESCHEMA, "attribute release needs liftoff=\"hold\"");
  return get(ld, n, "max", NULL, &c->max);
}

static int walk_body(loader *ld, const xmlNode *n, int parent, int depth)
{
  mbd_spec *s = ld->s;
  mbd_spec_body *b;
  const xmlNode *c;
  size_t nj = 0, nm = 0, ij = 0, im = 0;
  int idx, rc, inertials = 0;
  if (depth > MBD_XML_MAX_DEPTH)
    return fail(ld, n, MBD_ELIMIT, "bodies nested deeper than %d", MBD_XML_MAX_DEPTH);
  if ((rc = check_attrs(ld, n, E_BODY)) != 0) return rc;
  for (c = n->children; c; c = c->next) {
    int k = kind_of(c);
    if (k == E_JOINT) nj++;
    else if (k == E_MASS) nm++;
    else if (k == E_INERTIAL) {
      nm++;
      if (++inertials > 1)
        return fail(ld, c, MBD_ESCHEMA, "a second inertial (a body has at most one)");
    }
  }
  if ((size_t)s->n_bodies >= ld->count[E_BODY]) return nomem(ld, n);   /* cannot happen */
  idx = (int)s->n_bodies++;
  b = &s->bodies[idx];
  b->loc = loc_of(ld, n, E_BODY);
  b->parent = parent;
  if ((rc = get(ld, n, "name", NULL, &b->name)) != 0) return rc;
  if ((rc = get_vec(ld, n, "pos", b->pos)) != 0) return rc;
  if (nj) {
    if (!(b->joints = mbd_calloc(nj, sizeof *b->joints))) return nomem(ld, n);
    b->n_joints = nj;
  }
  if (nm) {
    if (!(b->masses = mbd_calloc(nm, sizeof *b->masses))) return nomem(ld, n);
    b->n_masses = nm;
  }
  for (c = n->children; c; c = c->next) {
    int k = kind_of(c);
    if (c->type != XML_ELEMENT_NODE) {
      if ((rc = check_other_child(ld, n, c)) != 0) return rc;
      continue;
    }
    switch (k) {
    case E_JOINT:
      if ((rc = check_attrs(ld, c, k)) || (rc = check_leaf(ld, c, k)) ||
          (rc = walk_joint(ld, c, &b->joints[ij++])))
        return rc;
      break;
    case E_INERTIAL:
    case E_MASS:
      if ((rc = check_attrs(ld, c, k)) || (rc = check_leaf(ld, c, k)) ||
          (rc = walk_mass(ld, c, k, b, &b->masses[im++])))
        return rc;
      break;
    case E_CONTACT:
    case E_STOP:
      if ((rc = check_attrs(ld, c, k)) || (rc = check_leaf(ld, c, k)) ||
          (rc = walk_contact(ld, c, k, idx)))
        return rc;
      break;
    case E_BODY:
      /* (bodies[] was allocated at its final size: b stays valid) */
      if ((rc = walk_body(ld, c, idx, depth + 1)) != 0) return rc;
      break;
    default:
      return unexpected(ld, c, E_BODY);
    }
  }
  return 0;
}

static int walk_section(loader *ld, const xmlNode *n)
{
  mbd_spec_section *sec = &ld->s->section;
  const xmlNode *c;
  size_t ns = 0, is = 0;
  int rc;
  sec->loc = loc_of(ld, n, E_SECTION);
  if ((rc = get(ld, n, "after", NULL, &sec->after)) != 0) return rc;
  if ((rc = get_list(ld, n, "independent", 1, &sec->n_independent, &sec->independent)) != 0)
    return rc;
  if ((rc = get(ld, n, "guess", NULL, &sec->guess)) != 0) return rc;
  if ((rc = get_list(ld, n, "negate", 0, &sec->n_negate, &sec->negate)) != 0) return rc;
  for (c = n->children; c; c = c->next) {
    if (c->type != XML_ELEMENT_NODE) continue;
    if (kind_of(c) != E_SWAP) return unexpected(ld, c, E_SECTION);
    ns++;
  }
  if (ns && !(sec->swaps = mbd_calloc(ns, sizeof *sec->swaps))) return nomem(ld, n);
  sec->n_swaps = ns;
  for (c = n->children; c; c = c->next) {
    mbd_spec_swap *w;
    if (c->type != XML_ELEMENT_NODE) {
      if ((rc = check_other_child(ld, n, c)) != 0) return rc;
      continue;
    }
    if ((rc = check_attrs(ld, c, E_SWAP)) || (rc = check_leaf(ld, c, E_SWAP))) return rc;
    w = &sec->swaps[is++];
    w->loc = loc_of(ld, c, E_SWAP);
    if ((rc = get(ld, c, "a", NULL, &w->a)) || (rc = get(ld, c, "b", NULL, &w->b))) return rc;
  }
  return 0;
}

static int walk_initial(loader *ld, const xmlNode *n)
{
  mbd_spec_initial *in = &ld->s->initial;
  const xmlNode *c;
  size_t nc = 0, ic = 0;
  int rc;
  in->loc = loc_of(ld, n, E_INITIAL);
  if ((rc = get_list(ld, n, "active", 0, &in->n_active, &in->active)) != 0) return rc;
  if ((rc = get_list(ld, n, "touching", 0, &in->n_touching, &in->touching)) != 0) return rc;
  for (c = n->children; c; c = c->next) {
    if (c->type != XML_ELEMENT_NODE) continue;
    if (kind_of(c) != E_COORD) return unexpected(ld, c, E_INITIAL);
    nc++;
  }
  if (nc && !(in->coords = mbd_calloc(nc, sizeof *in->coords))) return nomem(ld, n);
  in->n_coords = nc;
  for (c = n->children; c; c = c->next) {
    mbd_spec_init_coord *q;
    if (c->type != XML_ELEMENT_NODE) {
      if ((rc = check_other_child(ld, n, c)) != 0) return rc;
      continue;
    }
    if ((rc = check_attrs(ld, c, E_COORD)) || (rc = check_leaf(ld, c, E_COORD))) return rc;
    q = &in->coords[ic++];
    q->loc = loc_of(ld, c, E_COORD);
    if ((rc = get(ld, c, "name", NULL, &q->name)) || (rc = get(ld, c, "value", NULL, &q->value)) ||
        (rc = get(ld, c, "rate", NULL, &q->rate)))
      return rc;
  }
  return 0;
}

/* One top-level child of <model>. */
static int walk_top(loader *ld, const xmlNode *c)
{
  mbd_spec *s = ld->s;
  int k = kind_of(c), rc;
  if (k == E_BODY) return walk_body(ld, c, -1, 1);
  if (k == E_SECTION || k == E_INITIAL) {
    int *has = k == E_SECTION ? &s->has_section : &s->has_initial;
    if (*has)
      return fail(ld, c, MBD_ESCHEMA, "a second %s (a model has at most one)", rules[k].name);
    *has = 1;
    if ((rc = check_attrs(ld, c, k)) != 0) return rc;
    return k == E_SECTION ? walk_section(ld, c) : walk_initial(ld, c);
  }
  if (k != E_PARAM && k != E_WORLD && k != E_SPRING && k != E_TORQUE && k != E_GUARD &&
      k != E_FAIL)
    return unexpected(ld, c, E_MODEL);
  if ((rc = check_attrs(ld, c, k)) || (rc = check_leaf(ld, c, k))) return rc;
  switch (k) {
  case E_PARAM: {
    mbd_spec_param *p = &s->params[ld->i_param++];
    p->loc = loc_of(ld, c, k);
    if ((rc = get(ld, c, "name", NULL, &p->name)) || (rc = get(ld, c, "value", NULL, &p->value)) ||
        (rc = get(ld, c, "unit", NULL, &p->unit)) || (rc = get(ld, c, "desc", NULL, &p->desc)))
      return rc;
    return 0;
  }
  case E_WORLD:
    if (++ld->n_world > 1)
      return fail(ld, c, MBD_ESCHEMA, "a second world (a model has exactly one)");
    s->world_loc = loc_of(ld, c, k);
    if ((rc = get(ld, c, "gravity", NULL, &s->gravity)) ||
        (rc = get(ld, c, "slope", NULL, &s->slope)))
      return rc;
    return 0;
  case E_SPRING:
  case E_TORQUE: {
    mbd_spec_force *f = &s->forces[ld->i_force++];
    f->loc = loc_of(ld, c, k);
    if ((rc = get(ld, c, "name", NULL, &f->name)) != 0) return rc;
    if (k == E_TORQUE) {
      f->kind = MBD_FORCE_TORQUE;
      if ((rc = get(ld, c, "body", NULL, &f->body2)) || (rc = get(ld, c, "body1", NULL, &f->body1)) ||
          (rc = get(ld, c, "value", NULL, &f->value)))
        return rc;
      if (find_attr(c, "axis")) {
        if (ld->dim == 2)
          return fail(ld, c, MBD_ESCHEMA, "attribute axis is not allowed for a torque in a planar "
                                          "model (torques act about z; a spatial model, <world ... "
                                          "dim=\"3\"/>, takes an axis)");
        return get_vec(ld, c, "axis", f->axis);
      }
      return 0;
    }
    f->kind = MBD_FORCE_SPRING;
    if (find_attr(c, "joint") && (find_attr(c, "body1") || find_attr(c, "body2")))
      return fail(ld, c, MBD_ESCHEMA, "a spring takes either joint or body2 (and body1), not both");
    if (!find_attr(c, "joint") && !find_attr(c, "body2"))
      return fail(ld, c, MBD_ESCHEMA, "missing attribute body2 (or joint)");
    if ((rc = get(ld, c, "joint", NULL, &f->joint)) ||
        (rc = get(ld, c, "body1", NULL, &f->body1)) || (rc = get(ld, c, "body2", NULL, &f->body2)) ||
        (rc = get(ld, c, "stiffness", NULL, &f->stiffness)) ||
        (rc = get(ld, c, "damping", NULL, &f->damping)) ||
        (rc = get(ld, c, "rest", NULL, &f->rest)))
      return rc;
    return 0;
  }
  case E_GUARD: {
    mbd_spec_guard *g = &s->guards[ld->i_guard++];
    g->loc = loc_of(ld, c, k);
    if ((rc = get(ld, c, "contact", NULL, &g->contact)) || (rc = get(ld, c, "when", NULL, &g->when)))
      return rc;
    return 0;
  }
  default: {   /* E_FAIL */
    mbd_spec_fail *f = &s->fails[ld->i_fail++];
    f->loc = loc_of(ld, c, k);
    if ((rc = get(ld, c, "name", NULL, &f->name)) || (rc = get(ld, c, "when", NULL, &f->when)))
      return rc;
    return 0;
  }
  }
}

/* Allocate every array at its document-wide element count (exact for a valid
 * document; the prescan counted), zeroed so that mbd_spec_free can release a
 * partly filled spec. */
static int alloc_arrays(loader *ld, const xmlNode *root)
{
  mbd_spec *s = ld->s;
  size_t np = ld->count[E_PARAM], nb = ld->count[E_BODY];
  size_t nc = ld->count[E_CONTACT] + ld->count[E_STOP];
  size_t nf = ld->count[E_SPRING] + ld->count[E_TORQUE];
  size_t ng = ld->count[E_GUARD], nl = ld->count[E_FAIL];
  if ((np && !(s->params = mbd_calloc(np, sizeof *s->params))) ||
      (nb && !(s->bodies = mbd_calloc(nb, sizeof *s->bodies))) ||
      (nc && !(s->contacts = mbd_calloc(nc, sizeof *s->contacts))) ||
      (nf && !(s->forces = mbd_calloc(nf, sizeof *s->forces))) ||
      (ng && !(s->guards = mbd_calloc(ng, sizeof *s->guards))) ||
      (nl && !(s->fails = mbd_calloc(nl, sizeof *s->fails))))
    return nomem(ld, root);
  /* contacts, forces, guards, fails, params: the counts are the capacities
   * (all entries zeroed); trimmed to what was filled at the end */
  s->n_params = np;
  s->n_contacts = nc;
  s->n_forces = nf;
  s->n_guards = ng;
  s->n_fails = nl;
  return 0;
}

static int walk(loader *ld, const xmlDoc *doc)
{
  const xmlNode *root = xmlDocGetRootElement((xmlDoc *)doc), *c;
  mbd_spec *s = ld->s;
  int rc;
  if (!(s->file = mbd_strdup(ld->name))) return nomem(ld, NULL);
  if (kind_of(root) != E_MODEL)
    return fail(ld, root, MBD_ESCHEMA, "the root element must be model");
  if ((rc = check_attrs(ld, root, E_MODEL)) != 0) return rc;
  if ((rc = get(ld, root, "name", NULL, &s->name)) != 0) return rc;
  if ((rc = alloc_arrays(ld, root)) != 0) return rc;
  /* the world's dim first: it decides how many components every vector
   * has, wherever the world element stands */
  ld->dim = 2;
  for (c = root->children; c; c = c->next)
    if (kind_of(c) == E_WORLD) {
      const xmlAttr *d = find_attr(c, "dim");
      char *v = NULL;
      if (!d) break;
      if ((rc = get(ld, c, "dim", NULL, &v)) != 0) return rc;
      if (strcmp(v, "2") == 0) ld->dim = 2;
      else if (strcmp(v, "3") == 0) ld->dim = 3;
      else rc = fail(ld, c, MBD_ESCHEMA, "attribute dim must be 2 (planar) or 3 (spatial), not \"%s\"", v);
      mbd_free(v);
      if (rc) return rc;
      break;
    }
  s->dim = ld->dim;
  for (c = root->children; c; c = c->next) {
    if (c->type != XML_ELEMENT_NODE) rc = check_other_child(ld, root, c);
    else rc = walk_top(ld, c);
    if (rc) return rc;
  }
  if (ld->n_world == 0) return fail(ld, root, MBD_ESCHEMA, "missing element world");
  /* a valid document fills every slot; anything else was misplaced and
   * reported above */
  if (ld->i_param != s->n_params || ld->i_contact != s->n_contacts ||
      ld->i_force != s->n_forces || ld->i_guard != s->n_guards || ld->i_fail != s->n_fails ||
      s->n_bodies != ld->count[E_BODY])
    return fail(ld, root, MBD_ESCHEMA, "misplaced elements");
  return 0;
}

/* ---- stage 3: RelaxNG ---- */

/* > 0 invalid (ld->xe holds the first message), 0 valid, < 0 error code */
static int validate(loader *ld, xmlDoc *doc)
{
  xmlRelaxNGParserCtxtPtr pc;
  xmlRelaxNGPtr schema;
  xmlRelaxNGValidCtxtPtr vc;
  xml_first_error schema_err;
  int rc;
  memset(&schema_err, 0, sizeof schema_err);
  pc = xmlRelaxNGNewMemParserCtxt(mbd_xml_schema_rng, (int)mbd_xml_schema_rng_len);
  if (!pc) return nomem(ld, NULL);
  xmlRelaxNGSetParserStructuredErrors(pc, on_error, &schema_err);
  schema = xmlRelaxNGParse(pc);
  xmlRelaxNGFreeParserCtxt(pc);
  if (!schema)
    return mbd_err_set(ld->err, MBD_ESCHEMA, "%s: the built-in schema does not compile: %s",
                       ld->name, schema_err.have ? schema_err.msg : "unknown error");
  vc = xmlRelaxNGNewValidCtxt(schema);
  if (!vc) {
    xmlRelaxNGFree(schema);
    return nomem(ld, NULL);
  }
  memset(&ld->xe, 0, sizeof ld->xe);
  xmlRelaxNGSetValidStructuredErrors(vc, on_error, &ld->xe);
  rc = xmlRelaxNGValidateDoc(vc, doc);
  xmlRelaxNGFreeValidCtxt(vc);
  xmlRelaxNGFree(schema);
  if (rc < 0)
    return mbd_err_set(ld->err, MBD_ESCHEMA, "%s: schema validation failed internally",
                       ld->name);
  return rc > 0 ? 1 : 0;
}

/* ---- the driver ---- */

static xmlDoc *parse(loader *ld, const char *buf, size_t len)
{
  xmlParserCtxtPtr ctxt = xmlNewParserCtxt();
  xmlDoc *doc;
  if (!ctxt) {
    nomem(ld, NULL);
    return NULL;
  }
  ctxt->_private = ld;
  ctxt->sax->serror = on_parser_error;
  ctxt->sax->internalSubset = on_doctype;
  ctxt->sax->startElementNs = on_start_element;
  ctxt->sax->externalSubset = NULL;
  ctxt->loadsubset = 0;
  ctxt->replaceEntities = 0;
  ctxt->validate = 0;
  /* never XML_PARSE_NOENT, XML_PARSE_DTDLOAD, XML_PARSE_DTDVALID or
   * XML_PARSE_XINCLUDE; the DOCTYPE hook refuses DTDs before they load */
  doc = xmlCtxtReadMemory(ctxt, len ? buf : "", (int)len, NULL, NULL,
                          XML_PARSE_NONET | XML_PARSE_NOWARNING | XML_PARSE_BIG_LINES);
  if (ld->doctype_line > 0) {
    if (doc) xmlFreeDoc(doc);
    xmlFreeParserCtxt(ctxt);
    refuse_entities(ld, ld->doctype_line);
    return NULL;
  }
  if (!doc || !ctxt->wellFormed) {
    if (doc) xmlFreeDoc(doc);
    if (ld->xe.have && ld->xe.element[0])
      mbd_err_set(ld->err, MBD_EXML, "%s:%ld: element %s: malformed XML: %s", ld->name,
                  ld->xe.line > 0 ? ld->xe.line : 1, ld->xe.element, ld->xe.msg);
    else if (ld->xe.have)
      mbd_err_set(ld->err, MBD_EXML, "%s:%ld: malformed XML: %s", ld->name,
                  ld->xe.line > 0 ? ld->xe.line : 1, ld->xe.msg);
    else
      mbd_err_set(ld->err, MBD_EXML, "%s: cannot parse the document", ld->name);
    doc = NULL;
  }
  xmlFreeParserCtxt(ctxt);
  return doc;
}

static void walk_or_diagnose(loader *ld, xmlDoc *doc, int invalid)
{
  int rc = walk(ld, doc);
  if (!invalid || rc != 0) return;
  /* the walk found nothing: the schema's own message */
  if (ld->xe.have && ld->xe.element[0])
    mbd_err_set(ld->err, MBD_ESCHEMA, "%s:%ld: element %s: %s", ld->name, ld->xe.line,
                ld->xe.element, ld->xe.msg);
  else
    mbd_err_set(ld->err, MBD_ESCHEMA, "%s:%ld: %s", ld->name,
                ld->xe.line > 0 ? ld->xe.line : 1, ld->xe.have ? ld->xe.msg : "invalid model");
}

mbd_spec *mbd_xml_load_memory(const char *buf, size_t len, const char *name, mbd_err *err)
{
  loader ld;
  mbd_err e;   /* the stages read the code back, so never NULL */
  xmlDoc *doc;
  xmlStructuredErrorFunc old_serror;
  xmlGenericErrorFunc old_gerror;
  void *old_sctx, *old_gctx;
  int rc;

  memset(&ld, 0, sizeof ld);
  mbd_err_clear(&e);
  ld.name = name ? name : "<memory>";
  ld.err = &e;
  if (!buf && len) {
    mbd_err_set(err, MBD_EINVAL, "%s: NULL buffer", ld.name);
    return NULL;
  }
  if (len > (size_t)MBD_XML_MAX_BYTES) {
    mbd_err_set(err, MBD_ELIMIT, "%s: file too large (%zu bytes, limit %ld)", ld.name, len,
                (long)MBD_XML_MAX_BYTES);
    return NULL;
  }
  if (pthread_once(&lx_once, lx_load) != 0 || !lx_ok) {
    mbd_err_set(err, MBD_EIO, "%s: %s", ld.name, lx_why[0] ? lx_why : "libxml2 could not be loaded");
    return NULL;
  }
  if (!(ld.s = mbd_calloc(1, sizeof *ld.s))) {
    mbd_err_set(err, MBD_ENOMEM, "%s: out of memory", ld.name);
    return NULL;
  }

  xmlInitParser();
  /* libxml2's handlers are per thread; keep everything away from stderr */
  old_serror = xmlStructuredError;
  old_sctx = xmlStructuredErrorContext;
  old_gerror = xmlGenericError;
  old_gctx = xmlGenericErrorContext;
  xmlSetStructuredErrorFunc(&ld.xe, on_error);
  xmlSetGenericErrorFunc(NULL, on_generic);

  doc = parse(&ld, buf, len);
  if (doc && prescan(&ld, doc) == 0 && (rc = validate(&ld, doc)) >= 0)
    walk_or_diagnose(&ld, doc, rc > 0);
  if (doc) xmlFreeDoc(doc);

  xmlSetStructuredErrorFunc(old_sctx, old_serror);
  xmlSetGenericErrorFunc(old_gctx, old_gerror);

  if (e.code != MBD_OK) {
    if (err) *err = e;
    mbd_spec_free(ld.s);
    return NULL;
  }
  mbd_err_clear(err);
  return ld.s;
}

mbd_spec *mbd_xml_load(const char *path, mbd_err *err)
{
  FILE *f;
  char *buf = NULL, *nb;
  size_t len = 0, cap = 0, got;
  mbd_spec *s;
  if (!path) {
    mbd_err_set(err, MBD_EINVAL, "NULL path");
    return NULL;
  }
  f = fopen(path, "rb");
  if (!f) {
    mbd_err_set(err, MBD_EIO, "%s: cannot open: %s", path, strerror(errno));
    return NULL;
  }
  for (;;) {
    if (len == cap) {
      if (cap > (size_t)MBD_XML_MAX_BYTES) {
        mbd_free(buf);
        fclose(f);
        mbd_err_set(err, MBD_ELIMIT, "%s: file too large (limit %ld bytes)", path,
                    (long)MBD_XML_MAX_BYTES);
        return NULL;
      }
      cap = cap ? 2 * cap : 65536;
      if (cap > (size_t)MBD_XML_MAX_BYTES + 1) cap = (size_t)MBD_XML_MAX_BYTES + 1;
      if (!(nb = mbd_realloc(buf, cap))) {
        mbd_free(buf);
        fclose(f);
        mbd_err_set(err, MBD_ENOMEM, "%s: out of memory", path);
        return NULL;
      }
      buf = nb;
    }
    got = fread(buf + len, 1, cap - len, f);
    len += got;
    if (got == 0) break;
  }
  if (ferror(f)) {
    int e = errno;
    mbd_free(buf);
    fclose(f);
    mbd_err_set(err, MBD_EIO, "%s: cannot read: %s", path, strerror(e));
    return NULL;
  }
  fclose(f);
  if (len > (size_t)MBD_XML_MAX_BYTES) {
    mbd_free(buf);
    mbd_err_set(err, MBD_ELIMIT, "%s: file too large (limit %ld bytes)", path,
                (long)MBD_XML_MAX_BYTES);
    return NULL;
  }
  /* a file read before (the same bytes, the same libmbd) is not parsed again */
  if ((s = mbd_spec_cache_get(buf, len, path))) {
    mbd_free(buf);
    mbd_err_clear(err);
    return s;
  }
  s = mbd_xml_load_memory(buf, len, path, err);
  if (s) mbd_spec_cache_put(buf, len, s);
  mbd_free(buf);
  return s;
}
