function mbd_set_param (m, varargin)
  % MBD_SET_PARAM  Change parameters of a loaded model.
  %   mbd_set_param (m, 'gamma', 0.02, 'l', 0.5, ...)
  % Every later call (mbd_fixedpoint, mbd_simulate, ...) uses the new values;
  % a parameter change never recompiles the model.  An unknown name is the
  % error mbd:name.
  if (nargin < 3 || mod (numel (varargin), 2) ~= 0)
    error ('mbd:args', 'mbd_set_param: usage: mbd_set_param (m, ''name'', value, ...)');
  end
  for k = 1:2:numel (varargin)
    mbd_mex ('set_param', m, varargin{k}, varargin{k + 1});
  end
end
