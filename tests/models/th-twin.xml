<?xml version="1.0" encoding="UTF-8"?>
<!-- tests/models/th-twin.xml — two arms, mirror images of each other, on a
     base that slides vertically; each arm swings into its joint stop.  By
     symmetry both stops are struck at the same instant: the order of
     simultaneous events.  Torques keep the arms pressed into their stops
     afterwards (compressive stop forces, no lift-off). -->
<model name="th-twin">
  <param name="tau" value="0.043"/>
  <world gravity="0" slope="0"/>
  <body name="base">
    <joint name="y" type="slide" axis="0 1"/>
    <inertial mass="3.1" inertia="0.2"/>
    <body name="arm1">
      <joint name="a1" type="hinge"/>
      <inertial mass="0.7" inertia="0.013" com="0.25, 0"/>
      <stop name="stop1" joint="a1" max="0.3"/>
    </body>
    <body name="arm2">
      <joint name="a2" type="hinge"/>
      <inertial mass="0.7" inertia="0.013" com="-0.25, 0"/>
      <stop name="stop2" joint="a2" min="-0.3"/>
    </body>
  </body>
  <torque name="push1" body="arm1" value="tau"/>
  <torque name="push2" body="arm2" value="-tau"/>
  <initial>
    <coordinate name="a1" value="-0.2" rate="1.3"/>
    <coordinate name="a2" value="0.2" rate="-1.3"/>
  </initial>
</model>
