<?xml version="1.0" encoding="UTF-8"?>
<!-- A uniform ball on the slope (tests/test_contact3d.c): free in space
     (three slides, three hinges z-x-y), a sphere contact about its centre
     rolling without slip on the velocities.  Straight down the slope it
     accelerates at (5/7) g sin(gamma); the slides x and z and the last
     hinge are cyclic. -->
<model name="c3d-sphere">
  <param name="g" value="9.81" unit="m/s^2"/>
  <param name="gamma" value="0.0731" unit="rad"/>
  <param name="m" value="1.37" unit="kg"/>
  <param name="R" value="0.213" unit="m"/>
  <param name="I" value="0.4*m*R^2" unit="kg m^2" desc="uniform ball"/>
  <world gravity="g" slope="gamma" dim="3"/>
  <body name="ball">
    <joint name="x" type="slide" axis="1 0 0"/>
    <joint name="y" type="slide" axis="0 1 0"/>
    <joint name="z" type="slide" axis="0 0 1"/>
    <joint name="a" type="hinge" axis="0 0 1"/>
    <joint name="b" type="hinge" axis="1 0 0"/>
    <joint name="c" type="hinge" axis="0 1 0"/>
    <inertial mass="m" inertia="I I I" com="0 0 0"/>
    <contact name="foot" shape="sphere" center="0 0 0" radius="R"/>
  </body>
  <initial active="foot">
    <coordinate name="a" value="0"/>
  </initial>
</model>
