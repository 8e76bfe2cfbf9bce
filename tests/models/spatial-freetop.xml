<?xml version="1.0" encoding="UTF-8"?>
<!-- A free asymmetric top (tests/test_spatial.c): no gravity, the pivot at
     the centre of mass, hinges about z, x and y.  The principal moments
     along the body axes are parameters: the test spins it about body z and
     sets z to be the smallest, the intermediate or the largest axis.  Body y
     is never the intermediate axis, so the z-x-y angles stay away from
     their singular pose (body y along world z) on these motions. -->
<model name="spatial-free-top">
  <param name="Ix" value="0.42" unit="kg m^2"/>
  <param name="Iy" value="1.07" unit="kg m^2"/>
  <param name="Iz" value="0.71" unit="kg m^2"/>
  <world gravity="0" slope="0" dim="3"/>
  <body name="top">
    <joint name="psi" type="hinge" axis="0 0 1"/>
    <joint name="theta" type="hinge" axis="1 0 0"/>
    <joint name="phi" type="hinge" axis="0 1 0"/>
    <inertial mass="1" inertia="Ix Iy Iz"/>
  </body>
</model>
