# libmbd/bindings/python — the Python module mbd (issue 17, doc/python.md): a
# CPython extension on the public API alone (no -DMBD_INTERNAL_API), linked
# against the shared library, built when configure found a Python with NumPy
# (--with-python) and installed in PYTHON_SITE_DIR (under the prefix: a
# DESTDIR install, distcheck's too, puts it there as well).
if MBD_PYTHON
mbdpyexecdir = $(PYTHON_SITE_DIR)
mbdpyexec_LTLIBRARIES = libmbd/bindings/python/mbd.la
endif
libmbd_bindings_python_mbd_la_SOURCES = libmbd/bindings/python/mbdmodule.c
libmbd_bindings_python_mbd_la_CPPFLAGS = -I$(top_srcdir) $(PYTHON_CPPFLAGS)
libmbd_bindings_python_mbd_la_CFLAGS = $(AM_CFLAGS) -fvisibility=hidden -fno-strict-aliasing
libmbd_bindings_python_mbd_la_LIBADD = libmbd/libmbd.la
libmbd_bindings_python_mbd_la_LDFLAGS = -module -avoid-version -shared $(SAN_LDFLAGS)

# the tests (pytest, as TAP through tests/cli/python.sh; skipped without
# Python, NumPy or pytest and in the sanitizer build) and the documentation
AM_TESTS_ENVIRONMENT = MBD_PYTHON='$(PYTHON)'; export MBD_PYTHON;
dist_check_SCRIPTS += tests/cli/python.sh
EXTRA_DIST += tests/python/test_mbd.py tests/python/cancel_child.py doc/python.md
pyexamplesdir = $(docdir)/examples
dist_pyexamples_DATA = doc/examples/figure4.py

# installcheck: the installed module, imported from DESTDIR/prefix, gives
# the paper's fixed point
installcheck-local: installcheck-python
installcheck-python:
	@if test -n '$(PYTHON)'; then \
	  d='$(DESTDIR)$(PYTHON_SITE_DIR)'; \
	  test -f "$$d/mbd.so" || { echo "installcheck: no $$d/mbd.so"; exit 1; }; \
	  PYTHONPATH="$$d" LD_LIBRARY_PATH='$(DESTDIR)$(libdir)'$${LD_LIBRARY_PATH:+:$$LD_LIBRARY_PATH} \
	  PYTHONDONTWRITEBYTECODE=1 $(PYTHON) -c 'import sys, mbd; \
	    assert mbd.__file__.startswith(sys.argv[1]), mbd.__file__; \
	    fp = mbd.Model(sys.argv[2]).fixedpoint([0.15, -1.0, -1.0]); \
	    assert abs(fp.v - [0.20154469, -1.40516316, -1.12045882]).max() < 1e-8, fp.v; \
	    assert abs(sorted(abs(fp.eigenvalues))[-1] - 0.65445) < 1e-5; \
	    print("installcheck: the installed Python module", mbd.__file__, "gives v* =", fp.v)' \
	    "$$d" '$(DESTDIR)$(modelsdir)/compass.xml' || exit 1; \
	fi
.PHONY: installcheck-python
