function s = mbd_info (m)
  % MBD_INFO  The names and sizes of a model.
  %   s = mbd_info (m)  a struct: name, file, dim (2 or 3), coordinates,
  %       states ([q | qd] names, a rate is phi1'), params, contacts, section
  %       (the section's independent variables), lambda_size (contact force
  %       components), libmbd (the library version), api_version.
  s = mbd_mex ('info', m);
end
