function sw = mbd_sweep (m, param, from, to, npts, guess)
  % MBD_SWEEP  Follow the fixed point along a parameter (mbd-run sweep).
  %   sw = mbd_sweep (m, 'gamma', 0.005, 0.015, 11, guess)
  %   sw = mbd_sweep (m, 'gamma', 0.005, 0.015, 11)   from the model's guess
  % npts equally spaced values from `from` to `to`, each solved by Newton
  % from the last solutions (continuation); the model's parameter is left as
  % it was.  sw: param, value (npts x 1), v (npts x nv, NaN where no fixed
  % point was found), lambda (npts x nv complex eigenvalues), ok and stable
  % (logical npts x 1), done (the points computed).  Ctrl-C stops it between
  % points: mbd:interrupted.
  if (nargin < 5)
    error ('mbd:args', 'mbd_sweep: usage: sw = mbd_sweep (m, param, from, to, npts, guess)');
  end
  if (nargin < 6)
    guess = mbd_mex ('initial', m);
  end
  [value, v, re, im, ok, stable, done] = mbd_mex ('sweep', m, param, from, to, npts, guess);
  sw = struct ('param', param, 'value', value, 'v', v, 'lambda', complex (re, im), ...
               'ok', logical (ok), 'stable', logical (stable), 'done', done);
end
