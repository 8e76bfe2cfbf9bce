function mbd_free (m)
  % MBD_FREE  Release a model handle from mbd_load.
  %   mbd_free (m)   after this, m is an error (mbd:handle) for every mbd_*
  %                  function, mbd_free included.
  mbd_mex ('free', m);
end
