# libmbd/gait — Poincaré map, Jacobian, eigenvalues, Newton fixed points
libmbd_libmbd_la_SOURCES += libmbd/gait/gait.c libmbd/gait/sweep.c
noinst_HEADERS += libmbd/gait/gait.h
libmbd_libmbd_la_SOURCES += libmbd/gait/basin.c
noinst_HEADERS += libmbd/gait/basin.h
libmbd_libmbd_la_SOURCES += libmbd/gait/exact.c
noinst_HEADERS += libmbd/gait/exact.h
# the linearisation about a steady motion (mbd-run linearize)
libmbd_libmbd_la_SOURCES += libmbd/gait/linear.c
noinst_HEADERS += libmbd/gait/linear.h
# floor disturbances: the Gait Sensitivity Norm, the largest survivable step
libmbd_libmbd_la_SOURCES += libmbd/gait/robust.c
noinst_HEADERS += libmbd/gait/robust.h
# stochastic terrain: the mean first-passage time (Monte Carlo, Markov chain)
libmbd_libmbd_la_SOURCES += libmbd/gait/mfpt.c
noinst_HEADERS += libmbd/gait/mfpt.h
# the step maps to K floor levels from one shared stance phase (the chain's states)
libmbd_libmbd_la_SOURCES += libmbd/gait/multifloor.c
noinst_HEADERS += libmbd/gait/multifloor.h
