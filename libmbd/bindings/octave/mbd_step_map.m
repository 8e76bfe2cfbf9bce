function [sv, info] = mbd_step_map (m, v)
  % MBD_STEP_MAP  The step-to-step (Poincare) map S(v).
  %   [sv, info] = mbd_step_map (m, v)   v: the section's independent
  %       variables (mbd_info (m).section); info.outcome is 'completed' when
  %       the step was taken ('fail', ... when the walker fell: sv is then
  %       not a section point), info.period and info.length of the step.
  [sv, outcome, period, len] = mbd_mex ('step_map', m, v);
  info = struct ('outcome', outcome, 'period', period, 'length', len);
end
