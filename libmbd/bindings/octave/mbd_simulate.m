function traj = mbd_simulate (m, varargin)
  % MBD_SIMULATE  Simulate a model (the paper's wse_scw).
  %   traj = mbd_simulate (m, 'steps', 10)
  % Options (name, value pairs):
  %   'steps'        foot impacts to simulate (0: no limit; default 10)
  %   't_end'        the time limit (default Inf; steps 0 needs one)
  %   'section', v   start from the section point v (the paper's wse_ic)
  %   'q', q, 'qd', qd   start from these coordinates and rates
  %                  (default: the model's <initial> state)
  %   'max_samples'  the most samples a run may record (default 1e7)
  % traj is a struct of arrays, one row per sample (the start, every
  % integrator step, before and after every impact): t (N x 1), q and qd
  % (N x nq, columns named by coordinates), lambda (N x lambda_size contact
  % forces), kind (N x 1: 0 step, 1 before an impact, 2 after it, 3 a
  % lift-off, 4 a fail, 5 a slip) and contact (the contact of an event, 0
  % based; -1 none); events, a struct array (t, kind name, contact name) of
  % the samples that are not plain steps; outcome ('completed', 'fail', ...),
  % steps (the impacts taken), coordinates, and provenance (libmbd version,
  % model, file, parameters, options).  Ctrl-C stops the run: mbd:interrupted.
  opt = struct ('steps', 10, 't_end', Inf, 'section', [], 'q', [], 'qd', [], ...
                'max_samples', 1e7);
  if (mod (numel (varargin), 2) ~= 0)
    error ('mbd:args', 'mbd_simulate: options come in pairs: ''name'', value');
  end
  for k = 1:2:numel (varargin)
    name = varargin{k};
    if (~ischar (name) || ~isfield (opt, name))
      error ('mbd:args', 'mbd_simulate: unknown option %s (steps, t_end, section, q, qd, max_samples)', ...
             num2str (name));
    end
    opt.(name) = varargin{k + 1};
  end
  if (~isempty (opt.section) && (~isempty (opt.q) || ~isempty (opt.qd)))
    error ('mbd:args', 'mbd_simulate: give ''section'' or ''q'' and ''qd'', not both');
  end
  if (~isempty (opt.section))
    args = {'section', opt.section};
  elseif (~isempty (opt.q) || ~isempty (opt.qd))
    args = {'state', opt.q, opt.qd};
  else
    args = {'initial'};
  end
  [t, q, qd, lam, kind, contact, outcome, steps] = ...
      mbd_mex ('simulate', m, opt.steps, opt.t_end, opt.max_samples, args{:});
  info = mbd_mex ('info', m);
  kinds = {'step', 'impact-before', 'impact-after', 'liftoff', 'fail', 'slip'};
  ev = find (kind ~= 0);
  events = struct ('t', num2cell (t(ev)), 'kind', kinds(kind(ev) + 1)', 'contact', '');
  for k = 1:numel (ev)
    c = contact(ev(k));
    if (c >= 0 && c < numel (info.contacts) && kind(ev(k)) ~= 4)
      events(k).contact = info.contacts{c + 1};
    end
  end
  traj = struct ('t', t, 'q', q, 'qd', qd, 'lambda', lam, 'kind', kind, 'contact', contact, ...
                 'outcome', outcome, 'steps', steps);
  traj.events = events;
  traj.coordinates = info.coordinates;
  traj.provenance = struct ('libmbd', info.libmbd, 'model', info.name, 'model_file', info.file, ...
                            'params', mbd_params (m), 'start', args{1}, 'steps', opt.steps, ...
                            't_end', opt.t_end);
end
