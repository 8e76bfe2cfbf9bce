function mbd_set_option (m, varargin)
  % MBD_SET_OPTION  Integrator and analysis options of a loaded model.
  %   mbd_set_option (m, 'method', 'dopri5', 'rtol', 1e-10, ...)
  % Options (doc/api.md): method (rk4, dopri5), dt, rtol, atol,
  % step_time_max; for the analysis also map_steps, jacobian (exact,
  % forward, central), fd_step, max_iter, tol, fp_tol.  A number is given
  % as a number or as text.
  if (nargin < 3 || mod (numel (varargin), 2) ~= 0)
    error ('mbd:args', 'mbd_set_option: usage: mbd_set_option (m, ''name'', value, ...)');
  end
  for k = 1:2:numel (varargin)
    value = varargin{k + 1};
    if (isnumeric (value) && isreal (value) && isscalar (value))
      value = sprintf ('%.17g', double (value));
    end
    mbd_mex ('set_option', m, varargin{k}, value);
  end
end
