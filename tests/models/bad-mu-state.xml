<?xml version="1.0" encoding="UTF-8"?>
<!-- tests/test_friction.c: a friction coefficient that names a coordinate (mu is an expression of parameters) -->
<model name="bad-mu-state">
  <param name="k" value="-1"/>
  <world gravity="9.81" slope="0"/>
  <body name="disc">
    <joint name="x" type="slide" axis="1 0"/>
    <joint name="y" type="slide" axis="0 1"/>
    <joint name="th" type="hinge"/>
    <inertial mass="1" inertia="0.01" com="0, -0.1"/>
    <contact name="rim" shape="circle" center="0, 0" radius="0.3" mu="0.2 + th"/>
  </body>
  <initial active="rim"/>
</model>
