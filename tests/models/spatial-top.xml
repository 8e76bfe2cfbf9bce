<?xml version="1.0" encoding="UTF-8"?>
<!-- A heavy asymmetric top on a fixed pivot (tests/test_spatial.c): three
     hinges about z, x and y in series (each about the frame the earlier
     ones left), the centre of mass off every axis and a full inertia
     tensor with products of inertia (the tensor's entries about the CoM in
     the body frame: Ixx Iyy Izz Ixy Ixz Iyz). -->
<model name="spatial-top">
  <param name="g" value="9.81" unit="m/s^2"/>
  <param name="gamma" value="0.0731" unit="rad" desc="slope angle: gravity has a downhill part"/>
  <param name="m" value="1.37" unit="kg"/>
  <param name="tq" value="0" unit="N m" desc="drive torque (0: the energy tests; test_spatial sets it)"/>
  <world gravity="g" slope="gamma" dim="3"/>
  <body name="top" pos="0.013, 0.021, -0.008">
    <joint name="psi" type="hinge" axis="0 0 1"/>
    <joint name="theta" type="hinge" axis="1 0 0"/>
    <joint name="phi" type="hinge" axis="0 1 0"/>
    <inertial mass="m" inertia="0.0413 0.0291 0.0352 0.0031 -0.0017 0.0024" com="0.047, 0.213, -0.031"/>
    <mass name="tip" mass="0.113" pos="0.0, 0.31, 0.052"/>
  </body>
  <torque name="drive" body="top" value="tq" axis="0.36 0.48 0.8"/>
</model>
