/* libmbd/xml/spec_cache.h — model files read before, kept as specs.
 *
 * mbd_xml_load() looks a file's bytes up here before it parses them: a hit
 * is the mbd_spec the loader made from the same bytes with the same libmbd,
 * and neither libxml2 nor the schema is needed (issue 16: parsing, the
 * RelaxNG schema and loading libxml2 with ICU were a quarter of the time of
 * `mbd-run fixedpoint models/compass.xml`).  Only files that loaded without
 * error are stored, so every message about a bad file still comes from the
 * loader.
 *
 * An entry is $XDG_CACHE_HOME/libmbd/<key>.spec (libmbd/util/cache.h: the
 * directory and its checks).  The key hashes the file's bytes and the GNU
 * build ID of the object holding libmbd's code (the loader, the schema
 * compiled into it and this serialiser); without a build ID nothing is
 * cached.  An entry is written to a temporary file and renamed into place;
 * it is used only if it is a regular file of this user, writable by nobody
 * else, its header names the key, its checksum matches and every count and
 * index in it is in range; anything else is a miss (the file is parsed and
 * the entry replaced).  The spec's file name (and every loc.file) is the
 * path of this load, never the stored one.
 *
 * The library does not cache unless asked (as it compiles no code unless
 * asked): $MBD_SPEC_CACHE=on turns the cache on, off turns it off; mbd-run
 * turns it on by default (mbd_spec_cache_set_default). */
#ifndef MBD_XML_SPEC_CACHE_H
#define MBD_XML_SPEC_CACHE_H

#include <stddef.h>

#include "libmbd/xml/spec.h"

/* The default when $MBD_SPEC_CACHE is unset: 0 off (the library's), 1 on. */
void mbd_spec_cache_set_default(int on);

/* The spec read before from these bytes, its file set to `name`; NULL on a
 * miss (or no cache). */
mbd_spec *mbd_spec_cache_get(const char *buf, size_t len, const char *name);

/* Store s as read from these bytes; best effort (a cache that cannot be
 * written is skipped silently). */
void mbd_spec_cache_put(const char *buf, size_t len, const mbd_spec *s);

#endif
