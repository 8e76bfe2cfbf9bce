# mbd-run — the command-line program, one source file per subcommand
bin_PROGRAMS += mbd-run/mbd-run
mbd_run_mbd_run_SOURCES = mbd-run/main.c mbd-run/cli.c mbd-run/cli.h mbd-run/cmd_info.c \
	mbd-run/cmd_simulate.c mbd-run/cmd_fixedpoint.c mbd-run/cmd_analyse.c \
	mbd-run/cmd_sweep.c mbd-run/cmd_basin.c mbd-run/plot.c mbd-run/plot.h mbd-run/cmd_plot.c \
	mbd-run/cairo_dl.c mbd-run/cairo_dl.h \
	mbd-run/cmd_animate.c mbd-run/progress.c mbd-run/progress.h \
	mbd-run/record.c mbd-run/record.h mbd-run/cmd_rerun.c
# the linearisation about a steady motion
mbd_run_mbd_run_SOURCES += mbd-run/cmd_linearize.c
# floor disturbances: the Gait Sensitivity Norm, the survivable step (issue 18)
mbd_run_mbd_run_SOURCES += mbd-run/cmd_gsn.c
# stochastic terrain: the mean first-passage time (issue 18)
mbd_run_mbd_run_SOURCES += mbd-run/cmd_mfpt.c
# the model run when none is given (a file name in the models directory:
# the C code names no model)
mbd_run_mbd_run_CPPFLAGS = $(AM_CPPFLAGS) -DMBD_MODELDIR='"$(modelsdir)"' \
	-DMBD_DEFAULT_MODEL='"compass.xml"' \
	-DMBD_SRC_MODELDIR='"$(abs_top_srcdir)/models"' $(CAIRO_CFLAGS) \
	-DMBD_CAIRO_SONAME='"$(CAIRO_SONAME)"'
# not linked with $(CAIRO_LIBS): cairo is opened with dlopen on the first
# picture (mbd-run/cairo_dl.h), so a run that draws nothing does not load it
mbd_run_mbd_run_LDADD = $(MBD_RUN_LAPACK) libmbd/libmbd.la
# libtool's -static: the program links libmbd's archive (libmbd/.libs/libmbd.a)
# and the system's shared libraries, so that mbd-run/mbd-run in the build tree
# is the real binary, not a wrapper script re-linking or setting
# LD_LIBRARY_PATH on every call (about 60 ms a run, issue 16), and the
# installed program carries no rpath into the build tree.  (A build
# configured --disable-static falls back to the shared library and the
# wrapper.)
mbd_run_mbd_run_LDFLAGS = $(AM_LDFLAGS) -static
# the static LAPACK/BLAS archives when configure found them (configure.ac
# says why): before libmbd, so they define what it calls, and --as-needed
# so the shared LAPACK/BLAS that libmbd.la names are then not loaded
# (MBD_RUN_LAPACK, in LDADD above, is empty without them)
if MBD_STATIC_LAPACK
mbd_run_mbd_run_LDFLAGS += -Wl,--as-needed
endif
dist_models_DATA += models/compass.xml
# ./configure --with-mpi: mbd-run basin, sweep and mfpt distribute their work over MPI ranks
if MBD_MPI
mbd_run_mbd_run_SOURCES += mbd-run/mpi.c mbd-run/mpi.h
mbd_run_mbd_run_CPPFLAGS += -DMBD_HAVE_MPI=1 $(MPI_CFLAGS)
mbd_run_mbd_run_LDADD += $(MPI_LIBS)
endif
