<?xml version="1.0" encoding="UTF-8"?>
<!-- A 3D double pendulum (tests/test_spatial.c): two links, each on a
     two-hinge (universal) joint; the second joint's first axis is tilted
     and depends on a parameter (normalised symbolically); a spring on one
     hinge coordinate (joint=...) and a torque between the links about the
     elbow's second axis.  Principal moments on link 1, the six
     tensor entries on link 2. -->
<model name="spatial-double-pendulum">
  <param name="g" value="9.81" unit="m/s^2"/>
  <param name="gamma" value="0.0213" unit="rad"/>
  <param name="al" value="0.3517" unit="rad" desc="tilt of the elbow's first axis"/>
  <param name="k" value="2.137" unit="N m/rad" desc="elbow spring"/>
  <param name="te" value="0" unit="N m" desc="elbow drive (0: the energy tests)"/>
  <world gravity="g" slope="gamma" dim="3"/>
  <body name="upper">
    <joint name="a1" type="hinge" axis="0 0 1"/>
    <joint name="b1" type="hinge" axis="1 0 0"/>
    <inertial mass="1.13" inertia="0.0512 0.0071 0.0497" com="0.012, -0.351, 0.007"/>
    <body name="lower" pos="0.003, -0.702, 0.011">
      <joint name="a2" type="hinge" axis="sin(al), 0, cos(al)"/>
      <joint name="b2" type="hinge" axis="0.6 0 -0.8"/>
      <inertial mass="0.871" inertia="0.0381 0.0063 0.0369 0.0012 0.0007 -0.0009" com="-0.009, -0.288, 0.014"/>
    </body>
  </body>
  <spring name="elbow" joint="b2" stiffness="k" rest="0.127"/>
  <torque name="elbowdrive" body="lower" body1="upper" value="te" axis="0.6 0 -0.8"/>
</model>
