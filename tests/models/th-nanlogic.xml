<?xml version="1.0"?>
<!-- tests/test_hybrid.c: a NaN inside the logical operators of a condition.
     The compass walker of models/compass.xml; the term if(h > yh, 0, 0/0)
     is 0 while the hip is below h and NaN above it.  The fail 'fell-or-nan'
     has it inside a comparison under 'or', the guard of foot2 inside 'not'
     under 'and': a NaN operand makes the whole condition NaN (C would give
     a comparison with NaN false, so the fail would never fire and the guard
     would hold as without the term).  At the default hf = hg = 1 the term
     is 0 throughout (the hip stays near 0.4) and the walker walks; hf = 0
     makes the fail NaN at t = 0, hg = 0 the guard NaN at the first crossing
     of foot2's gap. -->
<model name="compass-nan-logic">
  <param name="hf" value="1" unit="m" desc="the hip height above which the fail is NaN"/>
  <param name="hg" value="1" unit="m" desc="the hip height above which the guard of foot2 is NaN"/>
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
  <guard contact="foot2" when="0 > phi1 and phi2 - phi1 > 0.05 and not (if(hg > yh, 0, 0/0) > 1)"/>
  <guard contact="foot1" when="0 > phi2 and phi1 - phi2 > 0.05"/>
  <fail name="fell" when="0.5*l > yh"/>
  <fail name="fell-or-nan" when="(if(hf > yh, 0, 0/0) > 1) or 0.1 > yh"/>
  <initial active="foot1">
    <coordinate name="phi1" value="0.2015" rate="-1.4052"/>
    <coordinate name="phi2" value="-phi1"  rate="-1.1205"/>
  </initial>
</model>
