function [lambda, info] = mbd_stability (m, v)
  % MBD_STABILITY  The eigenvalues of the step map's Jacobian at v, without
  % iterating (the paper's wse_lca).
  %   [lambda, info] = mbd_stability (m, v)   info as mbd_fixedpoint's;
  %   info.fixed says whether v is a fixed point (only then is info.stable
  %   a verdict).
  [~, re, im, J, info] = mbd_mex ('stability', m, v);
  lambda = complex (re, im);
  info.jacobian = J;
end
