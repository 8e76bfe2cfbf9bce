/* mbd-run/main.c — the command-line program: dispatch to the subcommands. */
#include <stdio.h>
#include <string.h>

#include "libmbd/tape/codegen.h"
#include "libmbd/xml/spec_cache.h"
#include "mbd-run/cli.h"
#include "mbd-run/plot.h"
#include "mbd-run/record.h"

static void usage(FILE *f)
{
  fputs("usage: mbd-run [MODEL] [--guess a,b,c] [--method rk4|dopri] [--dt DT] [--tol TOL]\n"
        "                        [--jacobian exact|forward|central] [--map-steps K] [--steps N]\n"
        "                        [--out walk.csv] [--set p=v]... [--format text|json]\n"
        "                        the paper's analysis (default: bundled model; also: mbd-run analyse)\n"
        "       mbd-run info MODEL [--set p=v]...\n"
        "       mbd-run simulate MODEL [--steps N] [--method rk4|dopri] [--dt DT] [--tol TOL]\n"
        "                        [--tmax T] [--floor h1,h2,...] [--set p=v]... [--out traj.csv]\n"
        "                        [--format text|json]\n"
        "       mbd-run fixedpoint MODEL [--guess a,b,c] [--method rk4|dopri] [--dt DT] [--tol TOL]\n"
        "                        [--jacobian exact|forward|central] [--map-steps K] [--max-iter N]\n"
        "                        [--fp-tol R] [--set p=v]... [--format text|json]\n"
        "       mbd-run stability MODEL --at a,b,c [--method rk4|dopri] [--dt DT] [--tol TOL]\n"
        "                        [--jacobian exact|forward|central] [--map-steps K] [--fp-tol R]\n"
        "                        [--set p=v]... [--format text|json]\n"
        "                        (fixedpoint, stability: [--plot eig.svg|png|pdf])\n"
        "       mbd-run sweep MODEL --param NAME --from A --to B [--points N] [--guess a,b,c]\n"
        "                        [--arclength [--ds X]] [--plot FILE] [--format text|csv|json]\n"
        "                        [--out FILE [--resume]] [--threads N] [--block B] [fixedpoint options]\n"
        "       mbd-run basin MODEL --x VAR:A:B:NX --y VAR:C:D:NY [--steps 30] [--tol 1e-6] [--guess a,b,c]\n"
        "                        [--out basin.csv] [--plot FILE] [--resume] [--threads N] [--set p=v]...\n"
        "                        [--method ...]\n"
        "       mbd-run plot MODEL [--steps N] [--out DIR] [--format svg|png|pdf] [--fixedpoint]\n"
        "                        [--guess a,b,c] [--method ...] [--dt DT] [--tol TOL] [--set p=v]...\n"
        "       mbd-run animate MODEL [--steps N] [--out walk.html] [--fixedpoint]\n"
        "                        [--slope-param NAME|none] [--method ...] [--set p=v]...\n"
        "       mbd-run linearize MODEL [--at NAME=VALUE,...] [--coords a,b] [--rates a',b'] [--hold x,y']\n"
        "                        [--param NAME --from A --to B [--n N] [--out FILE]] [--vectors]\n"
        "                        [--zero-tol R] [--set p=v]... [--format text|json|csv]\n"
        "       mbd-run gsn MODEL [--indicators period,length,speed,NAME...] [--steps N]\n"
        "                        [--survivable [--step-tol T] [--return-tol R] [--walk-steps N]\n"
        "                        [--hmax H]] [--param NAME --from A --to B [--points N]\n"
        "                        [--threads N] [--plot FILE] [--resume]]\n"
        "                        [--guess a,b,c] [--out FILE] [--format text|json|csv]\n"
        "                        Gait Sensitivity Norm and largest survivable floor step\n"
        "       mbd-run mfpt MODEL --sigma S|S1,S2,...|FROM:TO:N [--method mc|markov|both]\n"
        "                        [--walkers N] [--max-steps N] [--seed N] [--threads N]\n"
        "                        [--mesh axis|pca] [--cells N] [--heights K] [--span S] [--pilot N]\n"
        "                        [--exact-steps E] [--boundary map|spread] [--outside clamp|leave]\n"
        "                        [--interp multilinear|simplex]\n"
        "                        [--integrator rk4|dopri] [--plot FILE] [--out FILE] [--format text|json|csv]\n"
        "                        mean first-passage time on stochastic terrain (steps to a fall)\n"
        "       mbd-run rerun FILE [--model PATH] [-o OUT]\n"
        "                        run again the command recorded in an output file and compare\n"
        "       mbd-run --help | --version\n"
        "Every command: [--codegen off|auto|on] (generated code; default auto, $MBD_CODEGEN).\n"
        "               [--reduce on|off] (reduced equations per holonomic mode; default on, $MBD_REDUCE).\n"
        "See mbd-run(1).\n", f);
}

int main(int argc, char **argv)
{
  cli_record_argv(argc, argv);   /* before a subcommand reorders argv */
  /* model files read before are not parsed again ($MBD_SPEC_CACHE=off) */
  mbd_spec_cache_set_default(1);
  if (argc >= 2) {
    const char *c = argv[1];
    if (strcmp(c, "--help") == 0 || strcmp(c, "-h") == 0) {
      usage(stdout);
      return 0;
    }
    if (strcmp(c, "--version") == 0) {
      printf("mbd-run (libmbd) %s\n", MBD_VERSION);
      if (cmd_basin_mpi()) puts("features: mpi");
      /* generated code (issue 16): the compiler, or the interpreter only */
      if (mbd_codegen_cc())
        printf("codegen: %s (--codegen %s)\n", mbd_codegen_cc(),
               mbd_codegen_mode_name(mbd_codegen_mode_env(MBD_CODEGEN_AUTO)));
      else
        puts("codegen: none (interpreter only)");
      return 0;
    }
  }
  {
    /* a build without MPI started by mpirun would run the whole job once
     * per rank, every copy writing the same files */
    long size;
    char var[96];
    if (!cmd_basin_mpi() && cli_mpi_launcher(&size, var, sizeof var) && size != 1) {
      cli_error("started by an MPI launcher (%s), but this mbd-run was built without MPI: every rank "
                "would run the whole job and write the same files.  Reconfigure with "
                "./configure --with-mpi and rebuild, or run mbd-run without mpirun",
                var);
      return 2;
    }
  }
  if (argc >= 2) {
    const char *c = argv[1];
    if (strcmp(c, "info") == 0) return cmd_info(argc - 2, argv + 2);
    if (strcmp(c, "simulate") == 0) return cmd_simulate(argc - 2, argv + 2);
    if (strcmp(c, "fixedpoint") == 0) return cmd_fixedpoint(argc - 2, argv + 2);
    if (strcmp(c, "stability") == 0) return cmd_stability(argc - 2, argv + 2);
    if (strcmp(c, "sweep") == 0) return cmd_sweep(argc - 2, argv + 2);
    if (strcmp(c, "basin") == 0) return cmd_basin(argc - 2, argv + 2);
    if (strcmp(c, "plot") == 0) return cmd_plot(argc - 2, argv + 2);
    if (strcmp(c, "animate") == 0) return cmd_animate(argc - 2, argv + 2);
    if (strcmp(c, "linearize") == 0 || strcmp(c, "linearise") == 0) return cmd_linearize(argc - 2, argv + 2);
    if (strcmp(c, "rerun") == 0) return cmd_rerun(argc - 2, argv + 2);
    if (strcmp(c, "gsn") == 0) return cmd_gsn(argc - 2, argv + 2);
    if (strcmp(c, "mfpt") == 0) return cmd_mfpt(argc - 2, argv + 2);
    if (strcmp(c, "analyse") == 0 || strcmp(c, "analyze") == 0)
      return cmd_analyse(argc - 2, argv + 2);
    if (c[0] == '-' && strncmp(c, "--", 2) != 0) {
      cli_error("unknown option '%s'", c);
      usage(stderr);
      return 2;
    }
    if (strncmp(c, "--", 2) != 0 && !strstr(c, ".xml") && !strchr(c, '/')) {
      cli_error("unknown command '%s'", c);
      usage(stderr);
      return 2;
    }
  }
  return cmd_analyse(argc - 1, argv + 1);
}
