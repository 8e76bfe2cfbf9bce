<?xml version="1.0" encoding="UTF-8"?>
<!-- A rod standing on its tip (tests/test_pointfoot.c): a uniform rod of
     length 2l, free in space (three slides, three hinges z-x-y about the
     tip), a point foot at the tip.  Leaning from rest at theta from the
     vertical on the active foot it falls as an inverted pendulum about the
     foot: theta'' = m g l sin(theta) / (It + m l^2) = (3/4) g sin(theta) / l;
     the slides x, y, z are the foot's position. -->
<model name="c3d-point">
  <param name="g" value="9.81" unit="m/s^2"/>
  <param name="gamma" value="0" unit="rad"/>
  <param name="m" value="1.37" unit="kg"/>
  <param name="l" value="0.5" unit="m" desc="tip to centre of mass"/>
  <param name="It" value="m*l^2/3" unit="kg m^2" desc="across the rod, about its centre"/>
  <param name="Ia" value="0.01*It" unit="kg m^2" desc="about its axis"/>
  <world gravity="g" slope="gamma" dim="3"/>
  <body name="rod">
    <joint name="x" type="slide" axis="1 0 0"/>
    <joint name="y" type="slide" axis="0 1 0"/>
    <joint name="z" type="slide" axis="0 0 1"/>
    <joint name="a" type="hinge" axis="0 0 1"/>
    <joint name="b" type="hinge" axis="1 0 0"/>
    <joint name="c" type="hinge" axis="0 1 0"/>
    <inertial mass="m" inertia="It Ia It" com="0 l 0"/>
    <contact name="foot" shape="point" center="0 0 0"/>
  </body>
  <initial active="foot">
    <coordinate name="a" value="0.3"/>
    <coordinate name="b" value="0.2"/>
  </initial>
</model>
