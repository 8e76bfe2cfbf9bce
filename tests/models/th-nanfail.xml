<?xml version="1.0"?>
<!-- tests/test_hybrid.c: a fail condition that is NaN (neither true nor
     false).  The compass walker of models/compass.xml with one more fail:
     0 while the hip is below h0, 0/0 above it.  At the default h0 the hip
     rises past it during the first step (t about 0.07 s); with h0 = 0 the
     condition is NaN at t = 0. -->
<model name="compass-nan-fail">
  <param name="h0" value="0.398" unit="m" desc="the hip height above which the condition is NaN"/>
  <param name="l" value="0.4"/> <param name="r" value="0.1"/> <param name="c" value="0.1"/>
  <param name="m" value="1"/> <param name="I" value="0.01"/>
  <world gravity="9.81" slope="0.01"/>
  <body name="hip">
    <joint name="xh" type="slide" axis="1 0"/>
    <joint name="yh" type="slide" axis="0 1"/>
    <body name="leg1">
      <joint name="phi1" type="hinge"/>
      <inertial mass="m" inertia="I" com="0, -c"/>
      <contact name="foot1" shape="circle" center="0, -(l-r)" radius="r" liftoff="fail"/>
    </body>
    <body name="leg2">
      <joint name="phi2" type="hinge"/>
      <inertial mass="m" inertia="I" com="0, -c"/>
      <contact name="foot2" shape="circle" center="0, -(l-r)" radius="r" liftoff="fail"/>
    </body>
  </body>
  <guard contact="foot2" when="0 > phi1 and phi2 - phi1 > 0.05"/>
  <guard contact="foot1" when="0 > phi2 and phi1 - phi2 > 0.05"/>
  <fail name="fell" when="0.5*l > yh"/>
  <fail name="nan-above-h0" when="if(h0 > yh, 0, 0/0)"/>
  <initial active="foot1">
    <coordinate name="phi1" value="0.2015" rate="-1.4052"/>
    <coordinate name="phi2" value="-phi1"  rate="-1.1205"/>
  </initial>
</model>
