/* libmbd/xml/xml.h — reading a model file into an mbd_spec.
 *
 * The only code in libmbd that includes libxml2.  Parsing is safe by
 * construction: no network (XML_PARSE_NONET), no DTD loading, no external
 * entities, no entity substitution (a document with any entity declaration or
 * reference is refused), a file size limit, and the result is validated
 * against the RelaxNG schema models/mbd.rng (compiled into the library, so an
 * installed mbd-run needs no data file).  Every error names file, line and
 * element: "models/x.xml:12: element contact: missing attribute radius". */
#ifndef MBD_XML_XML_H
#define MBD_XML_XML_H

#include <stddef.h>

#include "libmbd/util/err.h"
#include "libmbd/xml/spec.h"

#define MBD_XML_MAX_BYTES   (16L << 20)   /* model file size */
#define MBD_XML_MAX_DEPTH   64            /* body nesting */
#define MBD_XML_MAX_ITEMS   10000         /* bodies, params, contacts, ... each */

/* Read and validate a model file.  Returns NULL and fills err on failure. */
mbd_spec *mbd_xml_load(const char *path, mbd_err *err);
/* Same from memory; `name` is used in messages as the file name. */
mbd_spec *mbd_xml_load_memory(const char *buf, size_t len, const char *name,
                              mbd_err *err);

#endif
