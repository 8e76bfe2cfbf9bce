function test_mbd (compass, srcdir)
  % tests/octave/test_mbd.m — the Octave binding (libmbd/bindings/octave):
  % the paper's fixed point and eigenvalues (Wisse & Schwab 2005, Table 2;
  % 0.65, 0.22 +- 0.30i) through mbd_fixedpoint, mbd_stability, mbd_step_map
  % and mbd_simulate, and every misuse: freed, forged and reused handles,
  % wrong types and sizes, bad files (their messages naming file and line),
  % unknown parameters and options.  Prints TAP lines without a plan
  % (tests/cli/octave.sh numbers on and adds it); run by octave-cli as
  % test_mbd (compass_xml, top_srcdir).
  global n_tap
  n_tap = 0;
  models = fullfile (srcdir, 'tests', 'models');

  m = mbd_load (compass);
  ok (isa (m, 'uint64') && isscalar (m), 'mbd_load gives a uint64 scalar handle');
  s = mbd_info (m);
  ok (strcmp (s.name, 'compass-round-feet') && s.dim == 2 && numel (s.coordinates) == 4 ...
      && isequal (s.section(:)', {'phi1', 'phi1''', 'phi2'''}) && numel (s.contacts) == 2, ...
      'mbd_info: name, dim, coordinates, section names, contacts');
  p = mbd_params (m);
  ok (isstruct (p) && p.gamma == 0.01 && p.l == 0.4 && p.r == 0.1, ...
      'mbd_params: Table 1 (gamma 0.01, l 0.4, r 0.1)');

  % ---- the paper ------------------------------------------------------------
  paper_v = [0.2015446889; -1.4051631609; -1.1204588166];
  paper_l = [0.654450; 0.217181 + 0.303655i; 0.217181 - 0.303655i];
  [v, lambda, info] = mbd_fixedpoint (m, [0.15; -1; -1]);
  ok (isequal (size (v), [3 1]) && max (abs (v - paper_v)) < 1e-9, ...
      sprintf ('fixed point from (0.15, -1, -1): %.10f %.10f %.10f', v));
  ok (info.converged && info.fixed && info.stable && info.residual < 1e-10 && info.iterations >= 1, ...
      sprintf ('info: converged in %d iterations, |S(v) - v| = %.1e, stable', info.iterations, info.residual));
  ok (iscomplex (lambda) && isequal (size (lambda), [3 1]) && max (abs (lambda - paper_l)) < 1e-6, ...
      sprintf ('eigenvalues %s', num2str (lambda.', '%.6f ')));
  ok (abs (info.max_abs - 0.654450) < 1e-6 && abs (info.period - 0.450270) < 1e-6 ...
      && isequal (size (info.jacobian), [3 3]), 'info.max_abs, period 0.450270 s, the 3 x 3 Jacobian');
  v2 = mbd_fixedpoint (m);
  ok (max (abs (v2 - paper_v)) < 1e-9, 'mbd_fixedpoint (m): from the model''s own guess, the same point');
  v3 = mbd_fixedpoint (m, [0.15, -1, -1]);
  ok (max (abs (v3 - paper_v)) < 1e-9, 'a row vector guess is accepted');
  [l2, i2] = mbd_stability (m, v);
  ok (max (abs (l2 - paper_l)) < 1e-6 && i2.fixed && i2.stable, 'mbd_stability at the fixed point');
  [sv, si] = mbd_step_map (m, v);
  ok (max (abs (sv - v)) < 1e-9 && strcmp (si.outcome, 'completed') && abs (si.length - 0.160419) < 1e-6, ...
      'mbd_step_map: S(v) = v, outcome completed, step length 0.160419 m');
  J = mbd_jacobian (m, v);
  ok (max (abs (J(:) - info.jacobian(:))) < 1e-12, 'mbd_jacobian = the Jacobian of mbd_fixedpoint');
  [~, sf] = mbd_step_map (m, [0.5; 3; 3]);
  ok (~strcmp (sf.outcome, 'completed'), sprintf ('a step that falls: outcome %s, not an error', sf.outcome));
  % Octave 7.3 corrupted its heap when a MEX file filled an interleaved
  % complex array; the binding returns parts: many calls, then allocation
  for k = 1:200
    lk = mbd_stability (m, v);
  end
  junk = rand (500); clear junk
  ok (max (abs (lk - paper_l)) < 1e-6, '200 eigenvalue calls leave the heap intact');

  % ---- simulate ---------------------------------------------------------------
  traj = mbd_simulate (m, 'steps', 10, 'section', v);
  nt = numel (traj.t);
  ok (strcmp (traj.outcome, 'completed') && traj.steps == 10 && nt > 4000 ...
      && isequal (size (traj.q), [nt 4]) && isequal (size (traj.qd), [nt 4]) ...
      && isequal (size (traj.lambda), [nt s.lambda_size]) && all (diff (traj.t) >= 0), ...
      sprintf ('mbd_simulate 10 steps: %d samples, q and qd %d x 4, t nondecreasing', nt, nt));
  ok (abs (traj.t(end) - 10 * 0.450270) < 1e-3 && numel (traj.events) == 20 ...
      && strcmp (traj.events(1).kind, 'impact-before') && strcmp (traj.events(2).kind, 'impact-after') ...
      && strcmp (traj.events(1).contact, 'foot2'), ...
      sprintf ('10 impacts at t = %.4f s: 20 events (before/after, foot2 first)', traj.t(end)));
  iphi1 = find (strcmp (traj.coordinates, 'phi1'));
  ok (abs (traj.q(1, iphi1) - v(1)) < 1e-12 && strcmp (traj.provenance.model, 'compass-round-feet') ...
      && strcmp (traj.provenance.libmbd, s.libmbd), 'the run starts at v; its provenance names model and library');
  t2 = mbd_simulate (m, 'steps', 0, 't_end', 0.2);
  ok (strcmp (t2.outcome, 'completed') && abs (t2.t(end) - 0.2) < 1e-9 && t2.steps == 0, ...
      'mbd_simulate to t_end = 0.2 from <initial>');
  q0 = traj.q(1, :); qd0 = traj.qd(1, :);
  t3 = mbd_simulate (m, 'steps', 1, 'q', q0, 'qd', qd0);
  ok (strcmp (t3.outcome, 'completed') && abs (t3.t(end) - traj.events(2).t) < 1e-9, ...
      'mbd_simulate from q, qd: the same first step');
  expect_error (@() mbd_simulate (m, 'steps', 10, 'max_samples', 100), 'mbd:limit', 'max_samples', ...
                'a run longer than max_samples');

  % ---- sweep: mbd-run sweep --param gamma --from 0.005 --to 0.015 --points 11
  sw = mbd_sweep (m, 'gamma', 0.005, 0.015, 11, [0.15; -1; -1]);
  ok (sw.done == 11 && all (sw.ok) && all (sw.stable) && isequal (size (sw.v), [11 3]) ...
      && abs (sw.v(1, 1) - 0.15891595) < 5e-9 && abs (sw.v(11, 1) - 0.23194846) < 5e-9 ...
      && abs (max (abs (sw.lambda(1, :))) - 0.793454) < 5e-7 ...
      && abs (max (abs (sw.lambda(11, :))) - 0.510807) < 5e-7 && max (abs (sw.v(6, :)' - paper_v)) < 1e-9, ...
      'mbd_sweep gamma 0.005 .. 0.015: the fixed points and max |lambda| of mbd-run sweep');
  ok (mbd_params (m).gamma == 0.01, 'mbd_sweep leaves the parameter as it was');
  expect_error (@() mbd_sweep (m, 'nosuch', 0, 1, 3, v), 'mbd:name', 'nosuch', 'mbd_sweep of an unknown parameter');
  expect_error (@() mbd_sweep (m, 'gamma', 0, 1, 0, v), 'mbd:args', 'npts', 'mbd_sweep of 0 points');

  % ---- parameters and options ------------------------------------------------
  mg = mbd_load (compass, 'gamma', 0.02, 'r', '0.5*0.2');
  pg = mbd_params (mg);
  ok (pg.gamma == 0.02 && abs (pg.r - 0.1) < 1e-15, 'mbd_load (file, ''gamma'', 0.02, ''r'', ''0.5*0.2'')');
  vg = mbd_fixedpoint (mg, [0.15; -1; -1]);
  mbd_set_param (m, 'gamma', 0.02);
  vs = mbd_fixedpoint (m, [0.15; -1; -1]);
  p = mbd_params (m);
  ok (p.gamma == 0.02 && max (abs (vs - vg)) < 1e-12 && max (abs (vs - paper_v)) > 1e-3, ...
      sprintf ('mbd_set_param gamma 0.02 = loading with it: phi1 = %.6f', vs(1)));
  mbd_set_param (m, 'gamma', 0.01);
  mbd_free (mg);
  mbd_set_option (m, 'method', 'dopri5', 'rtol', 1e-12, 'atol', 1e-12);
  vd = mbd_fixedpoint (m, [0.15; -1; -1]);
  mbd_set_option (m, 'method', 'rk4', 'dt', '1e-2');
  v10 = mbd_fixedpoint (m, [0.15; -1; -1]);
  dd = max (abs (vd - v)); d10 = max (abs (v10 - v));   % v: RK4 at dt = 1e-3
  ok (dd > 1e-12 && dd < 1e-9 && d10 > 1e-8 && d10 < 1e-5, ...
      sprintf ('mbd_set_option: dopri5 at 1e-12 moves v by %.1e, RK4 at dt = 0.01 by %.1e', dd, d10));
  mbd_set_option (m, 'method', 'rk4', 'dt', 1e-3);
  expect_error (@() mbd_set_param (m, 'nosuch', 1), 'mbd:name', 'nosuch', 'mbd_set_param of an unknown parameter');
  expect_error (@() mbd_set_option (m, 'nosuch', 1), 'mbd:name', 'nosuch', 'an unknown option');
  expect_error (@() mbd_set_option (m, 'dt', 'abc'), 'mbd:inval', 'abc', 'a bad option value');
  expect_error (@() mbd_load (compass, 'nosuch', 1), 'mbd:name', 'nosuch', 'mbd_load with an unknown parameter');
  expect_error (@() mbd_load (compass, 'gamma'), 'mbd:args', 'pairs', 'mbd_load with a name and no value');

  % ---- bad files: the library's message, file and line -----------------------
  expect_error (@() mbd_load (fullfile (models, 'nosuch.xml')), 'mbd:io', 'nosuch.xml', 'a missing file');
  expect_error (@() mbd_load (fullfile (models, 'bad-malformed.xml')), 'mbd:xml', 'bad-malformed.xml:12', ...
                'malformed XML: file:line');
  expect_error (@() mbd_load (fullfile (models, 'bad-unknown-element.xml')), '', ...
                'bad-unknown-element.xml:13', 'an unknown element: file:line');
  expect_error (@() mbd_load (fullfile (models, 'bad-undef-param.xml')), '', 'bad-undef-param.xml:', ...
                'an undefined parameter: file:line');
  pend = mbd_load (fullfile (models, 'lin-pendulum.xml'));
  expect_error (@() mbd_fixedpoint (pend, 0), 'mbd:model', 'no <section>', 'a model without a section: mbd_fixedpoint');
  expect_error (@() mbd_simulate (pend, 'section', 0), 'mbd:model', 'no <section>', '... mbd_simulate from a section');
  tp = mbd_simulate (pend, 'steps', 0, 't_end', 0.1);
  ok (strcmp (tp.outcome, 'completed') && isempty (tp.events), 'the pendulum simulates 0.1 s');
  mbd_free (pend);

  % ---- wrong types and sizes -------------------------------------------------
  expect_error (@() mbd_fixedpoint (m, 'abc'), 'mbd:args', 'real double', 'a string guess');
  expect_error (@() mbd_fixedpoint (m, [1 2]), 'mbd:args', 'has 2 values, the model needs 3', 'a guess of 2 values');
  expect_error (@() mbd_fixedpoint (m, [1 2 3] + 1i), 'mbd:args', 'real', 'a complex guess');
  expect_error (@() mbd_fixedpoint (m, single ([0.15 -1 -1])), 'mbd:args', 'double', 'a single guess');
  expect_error (@() mbd_fixedpoint (m, ones (3)), 'mbd:args', 'has 9 values', 'a matrix guess');
  expect_error (@() mbd_fixedpoint (m, [NaN; -1; -1]), 'mbd:', '', 'a NaN guess is an error');
  expect_error (@() mbd_fixedpoint (m, [0.5; 3; 3]), 'mbd:noconv', 'does not complete', ...
                'Newton from a guess that falls: mbd:noconv, the library''s reason');
  expect_error (@() mbd_step_map (m, {1, 2, 3}), 'mbd:args', '', 'a cell as v');
  expect_error (@() mbd_load (42), 'mbd:args', 'string', 'a number as file name');
  expect_error (@() mbd_set_param (m, 'gamma', 'x'), 'mbd:args', 'real double scalar', 'a string parameter value');
  expect_error (@() mbd_set_param (m, 'gamma', [1 2]), 'mbd:args', 'scalar', 'a vector parameter value');
  expect_error (@() mbd_simulate (m, 'bogus', 1), 'mbd:args', 'unknown option', 'an unknown simulate option');
  expect_error (@() mbd_simulate (m, 'steps', -1), 'mbd:args', 'steps', 'steps -1');
  expect_error (@() mbd_simulate (m, 'steps', 1.5), 'mbd:args', 'steps', 'steps 1.5');
  expect_error (@() mbd_simulate (m, 'steps', 0), 'mbd:args', 't_end', 'neither steps nor t_end');
  expect_error (@() mbd_simulate (m, 'section', v, 'q', q0), 'mbd:args', 'not both', 'section and q');
  expect_error (@() mbd_simulate (m, 'q', q0), 'mbd:args', '', 'q without qd');
  expect_error (@() mbd_mex ('nosuch'), 'mbd:args', 'unknown command', 'mbd_mex with an unknown command');
  expect_error (@() mbd_mex (), 'mbd:args', 'command', 'mbd_mex without arguments');
  expect_error (@() mbd_mex ('info'), 'mbd:args', 'argument', 'a command without its handle');
  expect_error (@() mbd_mex ('info', m, 1), 'mbd:args', 'argument', 'a command with too many arguments');

  % ---- handles: freed, forged, reused ----------------------------------------
  expect_error (@() mbd_info (1), 'mbd:handle', 'handle', 'a double as handle');
  expect_error (@() mbd_info ('m'), 'mbd:handle', 'handle', 'a string as handle');
  expect_error (@() mbd_info ([]), 'mbd:handle', 'handle', 'an empty handle');
  expect_error (@() mbd_info ([m m]), 'mbd:handle', 'handle', 'two handles at once');
  expect_error (@() mbd_info (int64 (m)), 'mbd:handle', 'handle', 'an int64 copy of a handle');
  expect_error (@() mbd_info (uint64 (12345)), 'mbd:handle', 'not a model handle', 'a forged uint64');
  expect_error (@() mbd_info (m + uint64 (65536)), 'mbd:handle', '', 'a handle of a later generation');
  expect_error (@() mbd_info (m + uint64 (100)), 'mbd:handle', '', 'a handle with another slot');
  expect_error (@() mbd_info (intmax ('uint64')), 'mbd:handle', '', 'uint64 max');
  old = m;
  mbd_free (m);
  expect_error (@() mbd_info (old), 'mbd:handle', 'freed', 'a freed handle: mbd_info');
  expect_error (@() mbd_fixedpoint (old, [0.15; -1; -1]), 'mbd:handle', 'freed', 'a freed handle: mbd_fixedpoint');
  expect_error (@() mbd_simulate (old), 'mbd:handle', 'freed', 'a freed handle: mbd_simulate');
  expect_error (@() mbd_free (old), 'mbd:handle', 'freed', 'mbd_free twice');
  m2 = mbd_load (compass);
  expect_error (@() mbd_info (old), 'mbd:handle', 'freed', 'a freed handle whose slot was reused');
  ok (strcmp (mbd_info (m2).name, 'compass-round-feet') && m2 ~= old, 'the new handle of the reused slot works');
  hs = cell (1, 40);
  for k = 1:40
    hs{k} = mbd_load (compass);
  end
  for k = 1:40
    mbd_free (hs{k});
  end
  ok (strcmp (mbd_info (m2).name, 'compass-round-feet'), '40 more models loaded and freed (the table grows)');
  clear mbd_mex
  ok (strcmp (mbd_info (m2).name, 'compass-round-feet'), 'a live handle survives clear mbd_mex (the MEX file is locked)');
  mbd_free (m2);
  clear mbd_mex
  m3 = mbd_load (compass);
  ok (max (abs (mbd_fixedpoint (m3, [0.15; -1; -1]) - paper_v)) < 1e-9, 'after clear mbd_mex: load and solve again');
  mbd_free (m3);
  printf ('# test_mbd.m: the end\n');
end

function ok (cond, desc)
  global n_tap
  n_tap = n_tap + 1;
  if (cond)
    printf ('ok %d - %s\n', n_tap, desc);
  else
    printf ('not ok %d - %s\n', n_tap, desc);
  end
  fflush (stdout);
end

% f() must fail with an identifier starting with id and a message containing text
function expect_error (f, id, text, desc)
  try
    f ();
    ok (false, [desc ': no error']);
  catch e
    good = ~isempty (e.identifier) && (isempty (id) || strncmp (e.identifier, id, numel (id))) ...
           && (isempty (text) || ~isempty (strfind (e.message, text)));
    ok (good, sprintf ('%s: %s (%s)', desc, e.identifier, e.message));
  end
end
