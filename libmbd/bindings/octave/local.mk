# libmbd/bindings/octave — the Octave / MATLAB binding (doc/octave.md): one
# MEX gateway on the public API, built with mkoctfile --mex against the
# shared library (run path $(libdir)), and its .m wrappers, installed
# together in $(pkgdatadir)/octave.  configure's MBD_OCTAVE (mkoctfile and
# octave-cli found, shared library, no sanitizers; --without-octave) builds
# it; the sources are distributed either way.
mbd_octave_m = libmbd/bindings/octave/mbd_load.m libmbd/bindings/octave/mbd_free.m \
	libmbd/bindings/octave/mbd_info.m libmbd/bindings/octave/mbd_params.m \
	libmbd/bindings/octave/mbd_set_param.m libmbd/bindings/octave/mbd_set_option.m \
	libmbd/bindings/octave/mbd_step_map.m libmbd/bindings/octave/mbd_jacobian.m \
	libmbd/bindings/octave/mbd_fixedpoint.m libmbd/bindings/octave/mbd_stability.m \
	libmbd/bindings/octave/mbd_simulate.m libmbd/bindings/octave/mbd_sweep.m
EXTRA_DIST += libmbd/bindings/octave/mbd_mex.c $(mbd_octave_m) doc/octave.md \
	tests/octave/test_mbd.m
dist_check_SCRIPTS += tests/cli/octave.sh
octavedir = $(pkgdatadir)/octave
if MBD_OCTAVE
octave_DATA = libmbd/bindings/octave/mbd_mex.mex $(mbd_octave_m)
mbd_octave_built = yes
endif
# mkoctfile writes its object next to the output: compile and link apart so
# that nothing is written to the (read-only in distcheck) source tree
libmbd/bindings/octave/mbd_mex.mex: libmbd/bindings/octave/mbd_mex.c libmbd/mbd.h libmbd/libmbd.la
	@$(MKDIR_P) libmbd/bindings/octave
	$(AM_V_GEN)$(MKOCTFILE) --mex -I$(top_srcdir) -c $(srcdir)/libmbd/bindings/octave/mbd_mex.c \
	  -o libmbd/bindings/octave/mbd_mex.o && \
	$(MKOCTFILE) --mex -o $@ libmbd/bindings/octave/mbd_mex.o \
	  -L$(top_builddir)/libmbd/.libs -lmbd -Wl,-rpath,$(libdir)
CLEANFILES += libmbd/bindings/octave/mbd_mex.mex libmbd/bindings/octave/mbd_mex.o

# `make installcheck`: the installed binding, from $(DESTDIR)$(octavedir),
# on the installed library and model
installcheck-local: installcheck-octave
installcheck-octave:
	@if test "$(mbd_octave_built)" != yes; then \
	  echo "installcheck: the Octave binding is not built (configure found no mkoctfile/octave-cli)"; exit 0; fi; \
	LD_LIBRARY_PATH='$(DESTDIR)$(libdir)'$${LD_LIBRARY_PATH:+:$$LD_LIBRARY_PATH}; \
	export LD_LIBRARY_PATH; \
	MBD_OCTAVE_DIR='$(DESTDIR)$(octavedir)' MBD_COMPASS='$(DESTDIR)$(modelsdir)/compass.xml' \
	MBD_SRCDIR='$(abs_top_srcdir)' MBD_BUILDDIR='$(abs_top_builddir)' \
	  $(SHELL) '$(srcdir)/tests/cli/octave.sh' >octave-installcheck.log 2>&1; rc=$$?; \
	cat octave-installcheck.log; rm -f octave-installcheck.log; \
	if [ $$rc != 0 ]; then echo "installcheck: the Octave binding FAILED"; exit 1; fi; \
	echo "installcheck: the Octave binding passes against the installed library"
.PHONY: installcheck-octave
