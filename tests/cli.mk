# tests/cli.mk — mbd-run command-line contracts
dist_check_SCRIPTS += tests/cli/fixedpoint.sh
dist_check_SCRIPTS += tests/cli/exit_status.sh
dist_check_SCRIPTS += tests/cli/units.sh
dist_check_SCRIPTS += tests/cli/fixedpoint_truth.sh
dist_check_SCRIPTS += tests/cli/vrolling.sh

# provenance in every output, --resume against the whole record, rerun (issue 19)
dist_check_SCRIPTS += tests/cli/provenance.sh
dist_check_SCRIPTS += tests/cli/startup.sh tests/cli/codegen.sh tests/cli/spec_cache.sh
# the Gait Sensitivity Norm, the survivable step, simulate --floor (issue 18)
dist_check_SCRIPTS += tests/cli/gsn.sh tests/cli/gsn_param.sh
# the mean first-passage time on stochastic terrain (issue 18)
dist_check_SCRIPTS += tests/cli/mfpt.sh
