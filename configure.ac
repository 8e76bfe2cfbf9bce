# configure.ac — libmbd: multibody dynamics for legged locomotion.
AC_PREREQ([2.69])
AC_INIT([libmbd], [0.1.0], [https://example.invalid/libmbd/issues], [libmbd])
AC_CONFIG_SRCDIR([libmbd/mbd.h])
AC_CONFIG_AUX_DIR([build-aux])
AC_CONFIG_MACRO_DIR([m4])
AC_REQUIRE_AUX_FILE([tap-driver.sh])
AM_INIT_AUTOMAKE([1.16 foreign subdir-objects -Wall -Werror])
AM_SILENT_RULES([yes])
AM_PROG_AR
LT_INIT
AC_PROG_CC
AC_PROG_AWK
PKG_PROG_PKG_CONFIG

# libtool version of the library (current:revision:age); the rules for
# changing it, and the soname they give, are in doc/api.md "Versioning"
AC_SUBST([MBD_LT_VERSION], [2:0:1])

AC_SEARCH_LIBS([cos], [m])

# --- libxml2 (pkg-config) ---
PKG_CHECK_MODULES([XML2], [libxml-2.0 >= 2.9], [],
  [AC_MSG_ERROR([libxml2 was not found. On Debian install it with: apt-get install libxml2-dev])])

# libmbd is compiled against libxml2's headers but opens the library with
# dlopen on the first model file it parses (libmbd/xml/load.c): a model read
# from the cache of read files (libmbd/xml/spec_cache.c) loads neither
# libxml2 nor ICU and libstdc++.  This is the name it opens: the soname of
# the library pkg-config's XML2_LIBS link.
AC_ARG_VAR([XML2_SONAME], [the libxml2 library libmbd opens to read model files (default: the soname of XML2_LIBS, else libxml2.so.2)])
AC_MSG_CHECKING([the libxml2 library to open])
AS_IF([test -z "$XML2_SONAME"], [
  mbd_x2_file=`$CC $LDFLAGS -print-file-name=libxml2.so 2>/dev/null`
  AS_IF([test -n "$mbd_x2_file" && test -f "$mbd_x2_file"],
    [XML2_SONAME=`objdump -p "$mbd_x2_file" 2>/dev/null | sed -n 's/^ *SONAME *//p' | head -n 1`])
  AS_IF([test -z "$XML2_SONAME"],
    [AS_CASE([$host_os], [darwin*], [XML2_SONAME=libxml2.2.dylib], [XML2_SONAME=libxml2.so.2])])])
AC_MSG_RESULT([$XML2_SONAME])
AC_DEFINE_UNQUOTED([MBD_XML2_SONAME], ["$XML2_SONAME"], [the libxml2 library libmbd opens])

# --- cairo (figures: mbd-run plot, the eigenvalue plot, basin images) ---
PKG_CHECK_MODULES([CAIRO], [cairo >= 1.16], [],
  [AC_MSG_ERROR([cairo was not found. On Debian install it with: apt-get install libcairo2-dev])])
# mbd-run is compiled against cairo's headers but opens the library with
# dlopen on its first picture (mbd-run/cairo_dl.h): a run that draws nothing
# does not load cairo and its dependencies.  This is the name it opens.
AC_ARG_VAR([CAIRO_SONAME], [the cairo library mbd-run opens for pictures (default libcairo.so.2; libcairo.2.dylib on macOS)])
AS_IF([test -z "$CAIRO_SONAME"],
  [AS_CASE([$host_os], [darwin*], [CAIRO_SONAME=libcairo.2.dylib], [CAIRO_SONAME=libcairo.so.2])])
AC_SUBST([CAIRO_SONAME])

# --- LAPACK / BLAS ---
AC_CHECK_LIB([blas], [dgemm_], [BLAS_LIBS=-lblas],
  [AC_MSG_ERROR([BLAS was not found. On Debian install it with: apt-get install libblas-dev])])
AC_CHECK_LIB([lapack], [dgeev_], [LAPACK_LIBS="-llapack $BLAS_LIBS"],
  [AC_MSG_ERROR([LAPACK was not found. On Debian install it with: apt-get install liblapack-dev])],
  [$BLAS_LIBS])
AC_SUBST([LAPACK_LIBS])

# mbd-run links the static LAPACK/BLAS archives when they are found: loading
# the shared ones (with libgfortran and libquadmath) was 1.3 ms of the
# 9 ms of a cached `mbd-run fixedpoint models/compass.xml` (issue 16,
# doc/performance.md).  The library libmbd.so keeps the shared ones (and
# with them the system's choice, e.g. OpenBLAS); --disable-static-lapack
# links mbd-run with them too.  The archives' LAPACK is the one the shared
# library names: mbd-run's results are the same bytes.
AC_ARG_ENABLE([static-lapack],
  [AS_HELP_STRING([--disable-static-lapack], [link mbd-run with the shared LAPACK/BLAS (default: the static archives, when found)])],
  [], [enable_static_lapack=auto])
MBD_RUN_LAPACK=
AC_MSG_CHECKING([for the static LAPACK/BLAS archives for mbd-run])
AS_IF([test "x$enable_static_lapack" != xno], [
  mbd_sl=
  for mbd_a in liblapack.a libblas.a libgfortran.a libquadmath.a; do
    mbd_f=`$CC $LDFLAGS -print-file-name=$mbd_a 2>/dev/null`
    AS_IF([test -n "$mbd_f" && test -f "$mbd_f"], [mbd_sl="$mbd_sl $mbd_f"],
      [test $mbd_a = libquadmath.a], [],
      [mbd_sl=; break])
  done
  dnl the four functions libmbd calls (gait.c, la.c) pull their part of the archives
  AS_IF([test -n "$mbd_sl"],
    [MBD_RUN_LAPACK="-Wl,-u,dgeev_,-u,dgesvd_,-u,dpotrf_,-u,dpotrs_$mbd_sl"])])
AS_IF([test -n "$MBD_RUN_LAPACK"], [AC_MSG_RESULT([yes])],
  [AS_IF([test "x$enable_static_lapack" = xyes],
    [AC_MSG_ERROR([--enable-static-lapack: liblapack.a, libblas.a or libgfortran.a not found (apt-get install liblapack-dev libblas-dev)])])
   AC_MSG_RESULT([no])])
AC_SUBST([MBD_RUN_LAPACK])
AM_CONDITIONAL([MBD_STATIC_LAPACK], [test -n "$MBD_RUN_LAPACK"])
AS_IF([test -n "$MBD_RUN_LAPACK"], [mbd_static_lapack=yes], [mbd_static_lapack=no])
AC_SUBST([mbd_static_lapack])

# --- SuiteSparse CHOLMOD (header and library) ---
mbd_save_CPPFLAGS=$CPPFLAGS
AC_CHECK_HEADER([suitesparse/cholmod.h], [],
  [AC_MSG_ERROR([CHOLMOD's header suitesparse/cholmod.h was not found. On Debian install it with: apt-get install libsuitesparse-dev])])
AC_CHECK_LIB([cholmod], [cholmod_start], [CHOLMOD_LIBS=-lcholmod],
  [AC_MSG_ERROR([the CHOLMOD library was not found. On Debian install it with: apt-get install libsuitesparse-dev])])
AC_SUBST([CHOLMOD_LIBS])
CPPFLAGS=$mbd_save_CPPFLAGS
# libmbd is compiled against CHOLMOD's header but opens the library with
# dlopen when a model first needs the sparse backend (libmbd/linalg/la.c):
# a run of a small model does not load CHOLMOD and its ordering libraries.
# This is the name it opens: the soname of the library -lcholmod links.
AC_ARG_VAR([CHOLMOD_SONAME], [the CHOLMOD library libmbd opens for the sparse backend (default: the soname of -lcholmod, else libcholmod.so.3)])
AC_MSG_CHECKING([the CHOLMOD library to open])
AS_IF([test -z "$CHOLMOD_SONAME"], [
  mbd_cm_file=`$CC $LDFLAGS -print-file-name=libcholmod.so 2>/dev/null`
  AS_IF([test -n "$mbd_cm_file" && test -f "$mbd_cm_file"],
    [CHOLMOD_SONAME=`objdump -p "$mbd_cm_file" 2>/dev/null | sed -n 's/^ *SONAME *//p' | head -n 1`])
  AS_IF([test -z "$CHOLMOD_SONAME"],
    [AS_CASE([$host_os], [darwin*], [CHOLMOD_SONAME=libcholmod.dylib], [CHOLMOD_SONAME=libcholmod.so.3])])])
AC_MSG_RESULT([$CHOLMOD_SONAME])
AC_DEFINE_UNQUOTED([MBD_CHOLMOD_SONAME], ["$CHOLMOD_SONAME"], [the CHOLMOD library libmbd opens])

# --- OpenMP (optional; parallel sweeps and basins) ---
AC_OPENMP

# --- MPI (optional: ./configure --with-mpi; mbd-run basin, sweep and mfpt over MPI ranks) ---
AC_ARG_WITH([mpi],
  [AS_HELP_STRING([--with-mpi@<:@=MPICC@:>@],
    [distribute mbd-run basin, sweep and mfpt over MPI ranks (Open MPI or MPICH; MPICC is the
     compiler wrapper to ask for the flags, default mpicc; or set MPI_CFLAGS
     and MPI_LIBS) @<:@default=no@:>@])],
  [], [with_mpi=no])
AC_ARG_VAR([MPI_CFLAGS], [C preprocessor flags for MPI (default: from mpicc or pkg-config ompi)])
AC_ARG_VAR([MPI_LIBS], [linker flags for MPI (default: from mpicc or pkg-config ompi)])
mbd_mpi=no
AS_IF([test "x$with_mpi" != xno], [
  AS_IF([test "x$with_mpi" = xyes], [mbd_mpicc=mpicc], [mbd_mpicc=$with_mpi])
  AS_IF([test "x${MPI_CFLAGS+set}${MPI_LIBS+set}" != xsetset], [
    AC_PATH_PROG([MBD_MPICC], [$mbd_mpicc])
    AC_MSG_CHECKING([for the MPI compiler and linker flags])
    AS_IF([test -n "$MBD_MPICC" && mbd_mpi_c=`$MBD_MPICC --showme:compile 2>/dev/null` &&
           mbd_mpi_l=`$MBD_MPICC --showme:link 2>/dev/null`],
      [mbd_mpi_how="$MBD_MPICC --showme"],
      [AS_IF([test -n "$PKG_CONFIG" && mbd_mpi_c=`$PKG_CONFIG --cflags ompi 2>/dev/null` &&
              mbd_mpi_l=`$PKG_CONFIG --libs ompi 2>/dev/null`],
        [mbd_mpi_how="pkg-config ompi"],
        [AS_IF([test -n "$PKG_CONFIG" && mbd_mpi_c=`$PKG_CONFIG --cflags mpich 2>/dev/null` &&
                mbd_mpi_l=`$PKG_CONFIG --libs mpich 2>/dev/null`],
          [mbd_mpi_how="pkg-config mpich"],
          [AC_MSG_RESULT([not found])
           AC_MSG_ERROR([--with-mpi: no MPI found (neither $mbd_mpicc --showme nor pkg-config ompi/mpich). On Debian install it with: apt-get install libopenmpi-dev openmpi-bin; or set MPI_CFLAGS and MPI_LIBS])])])])
    AC_MSG_RESULT([$mbd_mpi_how])
    AS_IF([test "x${MPI_CFLAGS+set}" != xset], [MPI_CFLAGS=$mbd_mpi_c])
    AS_IF([test "x${MPI_LIBS+set}" != xset], [MPI_LIBS=$mbd_mpi_l])
  ])
  mbd_save_CPPFLAGS=$CPPFLAGS
  mbd_save_LIBS=$LIBS
  CPPFLAGS="$CPPFLAGS $MPI_CFLAGS"
  LIBS="$MPI_LIBS $LIBS"
  AC_CHECK_HEADER([mpi.h], [],
    [AC_MSG_ERROR([--with-mpi: mpi.h was not found with MPI_CFLAGS='$MPI_CFLAGS'. On Debian install it with: apt-get install libopenmpi-dev])])
  AC_MSG_CHECKING([whether a program calling MPI_Init_thread links])
  AC_LINK_IFELSE([AC_LANG_PROGRAM([[#include <mpi.h>]],
      [[int p; MPI_Init_thread(0, 0, MPI_THREAD_SERIALIZED, &p); MPI_Finalize();]])],
    [AC_MSG_RESULT([yes])],
    [AC_MSG_RESULT([no])
     AC_MSG_ERROR([--with-mpi: cannot link an MPI program with MPI_LIBS='$MPI_LIBS'])])
  CPPFLAGS=$mbd_save_CPPFLAGS
  LIBS=$mbd_save_LIBS
  mbd_mpi=yes
  AC_DEFINE([MBD_HAVE_MPI], [1], [Define to 1 when mbd-run is built with MPI (--with-mpi).])
])
AC_SUBST([MPI_CFLAGS])
AC_SUBST([MPI_LIBS])
AM_CONDITIONAL([MBD_MPI], [test "x$mbd_mpi" = xyes])

# --- generated code (issue 16): the C compiler that compiles a model's
# tapes at run time (libmbd/tape/codegen.c), and libgccjit, measured against
# it by tests/bench/bench_codegen; both optional ---
AC_ARG_WITH([codegen-cc],
  [AS_HELP_STRING([--with-codegen-cc=PATH],
    [the C compiler that compiles models' equations at run time (default: the
     first of cc, gcc, clang on PATH; --without-codegen-cc: none, the
     interpreter only; $MBD_CODEGEN_CC overrides it at run time)])],
  [], [with_codegen_cc=check])
AS_CASE([$with_codegen_cc],
  [no], [mbd_codegen_cc=],
  [yes|check], [AC_PATH_PROGS([mbd_codegen_cc], [cc gcc clang])],
  [mbd_codegen_cc=$with_codegen_cc])
AS_IF([test -n "$mbd_codegen_cc"],
  [AC_DEFINE_UNQUOTED([MBD_CODEGEN_CC], ["$mbd_codegen_cc"],
    [The C compiler run by libmbd to compile generated code.])])
AC_MSG_CHECKING([for the run-time C compiler of generated code])
AC_MSG_RESULT([${mbd_codegen_cc:-none}])
AC_SEARCH_LIBS([dlopen], [dl])
mbd_gccjit=no
AC_CHECK_HEADER([libgccjit.h],
  [AC_CHECK_LIB([gccjit], [gcc_jit_context_acquire], [mbd_gccjit=yes])])
AM_CONDITIONAL([MBD_GCCJIT], [test "x$mbd_gccjit" = xyes])

# --- Python binding (issue 17; libmbd/bindings/python): the module mbd,
# built when a Python 3 with its headers and NumPy is found ---
AC_ARG_WITH([python],
  [AS_HELP_STRING([--with-python@<:@=PYTHON@:>@],
    [build the Python module mbd for PYTHON (default: auto, /usr/bin/python3,
     else python3 on PATH, when it has its headers and NumPy; --without-python:
     none).  It is installed in PYTHON_SITE_DIR])],
  [], [with_python=auto])
AC_ARG_VAR([PYTHON_SITE_DIR],
  [where the Python module mbd is installed (default: ${prefix}/lib/pythonX.Y/dist-packages
   for Debian's Python, .../site-packages for others)])
mbd_python=no
PYTHON=
AS_IF([test "x$with_python" != xno], [
  AS_CASE([$with_python], [yes|auto], [mbd_py_try="/usr/bin/python3 python3"], [mbd_py_try=$with_python])
  AC_MSG_CHECKING([for a Python 3 with headers and NumPy])
  for mbd_py in $mbd_py_try; do
    mbd_py_info=`$mbd_py -c 'import os, sys, sysconfig, numpy
inc = sysconfig.get_path("include")
assert sys.version_info >= (3, 8) and os.path.exists(os.path.join(inc, "Python.h"))
dist = any(p.endswith("dist-packages") for p in sys.path)
print("%d.%d" % sys.version_info[[:2]], "dist-packages" if dist else "site-packages", inc, numpy.get_include())' 2>/dev/null` || continue
    PYTHON=$mbd_py
    break
  done
  AS_IF([test -n "$PYTHON"], [
    set dummy $mbd_py_info
    AC_MSG_RESULT([$PYTHON (Python $[2])])
    PYTHON_CPPFLAGS="-I$[4] -I$[5]"
    AS_IF([test -z "$PYTHON_SITE_DIR"], [PYTHON_SITE_DIR="\${prefix}/lib/python$[2]/$[3]"])
    mbd_python=yes
  ], [
    AC_MSG_RESULT([no])
    AS_IF([test "x$with_python" != xauto],
      [AC_MSG_ERROR([--with-python: no Python 3 with its headers and NumPy ($mbd_py_try). On Debian install them with: apt-get install python3-dev python3-numpy])])
    AC_MSG_NOTICE([the Python module is not built (apt-get install python3-dev python3-numpy)])
  ])
])
AC_SUBST([PYTHON])
AC_SUBST([PYTHON_CPPFLAGS])
AC_SUBST([PYTHON_SITE_DIR])
AM_CONDITIONAL([MBD_PYTHON], [test "x$mbd_python" = xyes])
# --- end of the Python binding ---

# --- warnings and sanitizers ---
WARN_CFLAGS="-Wall -Wextra -Wshadow -Wstrict-prototypes -Wmissing-prototypes"
AC_ARG_ENABLE([werror],
  [AS_HELP_STRING([--enable-werror], [treat compiler warnings as errors])],
  [], [enable_werror=no])
AS_IF([test "x$enable_werror" = xyes], [WARN_CFLAGS="$WARN_CFLAGS -Werror"])
AC_SUBST([WARN_CFLAGS])

AC_ARG_ENABLE([sanitizers],
  [AS_HELP_STRING([--enable-sanitizers], [build with AddressSanitizer and UndefinedBehaviorSanitizer])],
  [], [enable_sanitizers=no])
SAN_CFLAGS=
SAN_LDFLAGS=
AS_IF([test "x$enable_sanitizers" = xyes], [
  SAN_CFLAGS="-fsanitize=address,undefined -fno-sanitize-recover=undefined -fno-omit-frame-pointer"
  SAN_LDFLAGS="-fsanitize=address,undefined"
])
AC_SUBST([SAN_CFLAGS])
AC_SUBST([enable_sanitizers])
AC_SUBST([SAN_LDFLAGS])
AM_CONDITIONAL([SANITIZERS], [test "x$enable_sanitizers" = xyes])

# --- Octave / MATLAB MEX binding (issue 17; libmbd/bindings/octave/):
# built with mkoctfile --mex when it and octave-cli are found, on the shared
# library, not in a sanitizer build (Octave would need the ASan runtime
# preloaded); --without-octave disables it ---
AC_ARG_WITH([octave],
  [AS_HELP_STRING([--without-octave],
    [do not build the Octave MEX binding (default: build it when mkoctfile and
     octave-cli are found)])],
  [], [with_octave=check])
mbd_octave=no
AS_IF([test "x$with_octave" != xno], [
  AC_PATH_PROG([MKOCTFILE], [mkoctfile])
  AC_PATH_PROG([OCTAVE_CLI], [octave-cli])
  AC_MSG_CHECKING([whether to build the Octave MEX binding])
  AS_IF([test -z "$MKOCTFILE" || test -z "$OCTAVE_CLI"],
          [mbd_octave_why="no mkoctfile or octave-cli; on Debian: apt-get install octave octave-dev"],
        [test "x$enable_shared" = xno], [mbd_octave_why="--disable-shared"],
        [test "x$enable_sanitizers" = xyes], [mbd_octave_why="--enable-sanitizers"],
        [mbd_octave=yes])
  AS_IF([test "x$mbd_octave" = xyes], [AC_MSG_RESULT([yes])], [AC_MSG_RESULT([no ($mbd_octave_why)])])
  AS_IF([test "x$with_octave" = xyes && test "x$mbd_octave" = xno],
    [AC_MSG_ERROR([--with-octave: cannot build the Octave binding ($mbd_octave_why)])])
], [AC_MSG_CHECKING([whether to build the Octave MEX binding])
    AC_MSG_RESULT([no (--without-octave)])])
AM_CONDITIONAL([MBD_OCTAVE], [test "x$mbd_octave" = xyes])
# --- end of the Octave binding ---

AC_CONFIG_HEADERS([config.h])
AC_CONFIG_FILES([Makefile libmbd.pc])
AC_OUTPUT
