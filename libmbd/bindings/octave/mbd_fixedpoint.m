function [v, lambda, info] = mbd_fixedpoint (m, guess)
  % MBD_FIXEDPOINT  A fixed point of the step map by Newton-Raphson.
  %   [v, lambda, info] = mbd_fixedpoint (m, guess)
  %   [v, lambda, info] = mbd_fixedpoint (m)   from the model's own guess
  % v: the fixed point (a column); lambda: the eigenvalues of the Jacobian
  % there (complex column, by the library's order); info: converged, fixed,
  % stable, iterations, residual, max_abs, period, length and jacobian.
  % When Newton cannot go on the error is mbd:noconv.
  if (nargin < 2)
    guess = mbd_mex ('initial', m);
  end
  [v, re, im, J, info] = mbd_mex ('fixedpoint', m, guess);
  lambda = complex (re, im);
  info.jacobian = J;
end
