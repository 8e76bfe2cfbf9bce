function p = mbd_params (m)
  % MBD_PARAMS  The current parameters of a model as a struct.
  %   p = mbd_params (m)   p.gamma, p.l, ... (set them with mbd_set_param)
  [names, values] = mbd_mex ('params', m);
  p = cell2struct (num2cell (values(:)), names(:), 1);
end
