# tests/cli.mk — mbd-run command-line contracts
dist_check_SCRIPTS += tests/cli/fixedpoint.sh
dist_check_SCRIPTS += tests/cli/exit_status.sh
dist_check_SCRIPTS += tests/cli/units.sh
dist_check_SCRIPTS += tests/cli/fixedpoint_truth.sh
dist_check_SCRIPTS += tests/cli/startup.sh tests/cli/codegen.sh
