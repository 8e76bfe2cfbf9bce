/* libmbd/mbd.h — the public C API of libmbd, one include for all layers:
 *
 *   model.xml --xml/--> mbd_spec --compile/--> mbd_model (const)
 *             --engine/--> mbd_data (state) ; hybrid/ + integ/ --> gait/
 *
 * Every function returns 0 (MBD_OK) on success, > 0 for information and < 0
 * for errors, with a message in an mbd_err; see libmbd/util/err.h. */
#ifndef MBD_MBD_H
#define MBD_MBD_H

#include "libmbd/util/err.h"
#include "libmbd/util/alloc.h"
#include "libmbd/sym/sym.h"
#include "libmbd/tape/tape.h"
#include "libmbd/xml/spec.h"
#include "libmbd/xml/xml.h"
#include "libmbd/compile/model.h"
#include "libmbd/linalg/la.h"
#include "libmbd/engine/engine.h"
#include "libmbd/integ/integ.h"
#include "libmbd/hybrid/hybrid.h"
#include "libmbd/gait/gait.h"
#include "libmbd/gait/basin.h"
#include "libmbd/gait/exact.h"
#include "libmbd/gait/robust.h"
#include "libmbd/engine/tangent.h"
#include "libmbd/gait/linear.h"
#include "libmbd/prov/prov.h"

#define MBD_VERSION "0.1.0"

#endif
