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

# libtool version of the library (current:revision:age)
AC_SUBST([MBD_LT_VERSION], [0:0:0])

AC_SEARCH_LIBS([cos], [m])

# --- libxml2 (pkg-config) ---
PKG_CHECK_MODULES([XML2], [libxml-2.0 >= 2.9], [],
  [AC_MSG_ERROR([libxml2 was not found. On Debian install it with: apt-get install libxml2-dev])])

# --- cairo (figures: mbd-run plot, the eigenvalue plot, basin images) ---
PKG_CHECK_MODULES([CAIRO], [cairo >= 1.16], [],
  [AC_MSG_ERROR([cairo was not found. On Debian install it with: apt-get install libcairo2-dev])])

# --- LAPACK / BLAS ---
AC_CHECK_LIB([blas], [dgemm_], [BLAS_LIBS=-lblas],
  [AC_MSG_ERROR([BLAS was not found. On Debian install it with: apt-get install libblas-dev])])
AC_CHECK_LIB([lapack], [dgeev_], [LAPACK_LIBS="-llapack $BLAS_LIBS"],
  [AC_MSG_ERROR([LAPACK was not found. On Debian install it with: apt-get install liblapack-dev])],
  [$BLAS_LIBS])
AC_SUBST([LAPACK_LIBS])

# --- SuiteSparse CHOLMOD (header and library) ---
mbd_save_CPPFLAGS=$CPPFLAGS
AC_CHECK_HEADER([suitesparse/cholmod.h], [],
  [AC_MSG_ERROR([CHOLMOD's header suitesparse/cholmod.h was not found. On Debian install it with: apt-get install libsuitesparse-dev])])
AC_CHECK_LIB([cholmod], [cholmod_start], [CHOLMOD_LIBS=-lcholmod],
  [AC_MSG_ERROR([the CHOLMOD library was not found. On Debian install it with: apt-get install libsuitesparse-dev])])
AC_SUBST([CHOLMOD_LIBS])
CPPFLAGS=$mbd_save_CPPFLAGS

# --- OpenMP (optional; parallel sweeps and basins) ---
AC_OPENMP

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
AC_SUBST([SAN_LDFLAGS])
AM_CONDITIONAL([SANITIZERS], [test "x$enable_sanitizers" = xyes])

AC_CONFIG_HEADERS([config.h])
AC_CONFIG_FILES([Makefile libmbd.pc])
AC_OUTPUT
