<?xml version="1.0"?>
<!-- tests/models/tc-compass.xml — a compass walker whose legs may differ
     (every leg parameter is per leg), for tests/test_compile.c: its M̄ and f̄
     are checked against a hand derivation.  Leg i: hinge phi_i on a hip with
     slide joints xh, yh; CoM at (w_i, -c_i) in the leg frame; a round foot of
     radius r whose centre is l - r below the hip; a stop on phi2. -->
<model name="tc-compass-asymmetric">
  <param name="g"     value="9.7803"/>
  <param name="gamma" value="0.0237"/>
  <param name="l"     value="0.4130"/>
  <param name="r"     value="0.0917"/>
  <param name="m1"    value="1.137"/>
  <param name="m2"    value="0.862"/>
  <param name="I1"    value="0.0123"/>
  <param name="I2"    value="0.0089"/>
  <param name="c1"    value="0.1093"/>
  <param name="c2"    value="0.1471"/>
  <param name="w1"    value="0.0131"/>
  <param name="w2"    value="-0.0217"/>
  <param name="split" value="1.3"/>
  <world gravity="g" slope="gamma"/>
  <body name="hip">
    <joint name="xh" type="slide" axis="1 0"/>
    <joint name="yh" type="slide" axis="0 1"/>
    <body name="leg1">
      <joint name="phi1" type="hinge"/>
      <inertial mass="m1" inertia="I1" com="w1, -c1"/>
      <contact name="foot1" shape="circle" center="0, -(l-r)" radius="r"/>
    </body>
    <body name="leg2">
      <joint name="phi2" type="hinge"/>
      <inertial mass="m2" inertia="I2" com="w2, -c2"/>
      <contact name="foot2" shape="circle" center="0, -(l-r)" radius="r"/>
      <stop name="stop2" joint="phi2" max="split"/>
    </body>
  </body>
</model>
