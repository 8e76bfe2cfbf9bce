function m = mbd_load (file, varargin)
  % MBD_LOAD  Load and compile a libmbd model file.
  %   m = mbd_load (file)                    the model with its own parameters
  %   m = mbd_load (file, 'gamma', 0.02, ...) with parameters overridden; a
  %       value is a number or an expression of the parameters ('2*r')
  % m is a handle (a uint64 scalar) for mbd_fixedpoint, mbd_simulate, ...;
  % release it with mbd_free (m).  Errors (identifier mbd:io, mbd:xml,
  % mbd:schema, mbd:name, ...) carry the library's message: file, line and
  % element.  See doc/octave.md.
  if (nargin < 1)
    error ('mbd:args', 'mbd_load: usage: m = mbd_load (file, ''name'', value, ...)');
  end
  if (mod (numel (varargin), 2) ~= 0)
    error ('mbd:args', 'mbd_load: parameters come in pairs: ''name'', value');
  end
  set = cell (1, numel (varargin) / 2);
  for k = 1:2:numel (varargin)
    name = varargin{k};
    value = varargin{k + 1};
    if (~ischar (name) || size (name, 1) > 1)
      error ('mbd:args', 'mbd_load: argument %d must be a parameter name', k + 1);
    end
    if (ischar (value) && size (value, 1) <= 1)
      text = value;
    elseif (isnumeric (value) && isreal (value) && isscalar (value))
      text = sprintf ('%.17g', double (value));
    else
      error ('mbd:args', 'mbd_load: the value of %s must be a real scalar or an expression', name);
    end
    set{(k + 1) / 2} = [name '=' text];
  end
  m = mbd_mex ('load', file, set);
end
