function J = mbd_jacobian (m, v)
  % MBD_JACOBIAN  The Jacobian dS/dv of the step map at v (the method of
  % option 'jacobian': exact by default).
  J = mbd_mex ('jacobian', m, v);
end
