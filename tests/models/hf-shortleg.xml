<?xml version="1.0" encoding="UTF-8"?>
<!-- tests/models/hf-shortleg.xml (tests/test_numfail): one round-footed leg
     of length l = 0.4 under a hip that the section keeps at yh = 1 (the hip
     height is an independent variable), so the foot cannot reach the floor:
     completing the dependent coordinates (Newton on phi) cannot converge. -->
<model name="hf-shortleg">
  <param name="l" value="0.4"/>
  <param name="r" value="0.1"/>
  <world gravity="9.81" slope="0"/>
  <body name="hip">
    <joint name="xh" type="slide" axis="1 0"/>
    <joint name="yh" type="slide" axis="0 1"/>
    <mass name="hipmass" mass="1" pos="0, 0"/>
    <body name="leg">
      <joint name="phi" type="hinge"/>
      <inertial mass="1" inertia="0.01" com="0, -0.1"/>
      <contact name="foot" shape="circle" center="0, -(l-r)" radius="r"/>
    </body>
  </body>
  <section after="foot" independent="yh phi'"/>
  <initial active="foot">
    <coordinate name="yh" value="1.0" rate="0"/>
    <coordinate name="phi" value="0.3" rate="0.5"/>
  </initial>
</model>
