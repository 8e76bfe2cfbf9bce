<?xml version="1.0" encoding="UTF-8"?>
<!-- tests/models/th-foot-below.xml (tests/test_gait.c, tests/cli/bad_state.sh):
     models/compass.xml without its section, with foot 2 neither active nor
     touching and phi2 = -phi1 + dphi.  At dphi = 0.03 the foot starts
     1.67 mm inside the floor (its guard is false there, which does not
     matter at the start): refused; at dphi = -0.03 it is above the floor. -->
<model name="compass-foot-below">
  <param name="dphi"  value="0.03"  unit="rad"   desc="phi2 + phi1 at the start (th-foot-below)"/>
  <param name="g"     value="9.81" unit="m/s^2" desc="gravity"/>
  <param name="gamma" value="0.01" unit="rad"   desc="slope angle"/>
  <param name="l"     value="0.4"  unit="m"     desc="leg length"/>
  <param name="r"     value="0.1"  unit="m"     desc="foot radius"/>
  <param name="c"     value="0.1"  unit="m"     desc="CoM below the hip, along the leg"/>
  <param name="w"     value="0"    unit="m"     desc="CoM offset, perpendicular to the leg"/>
  <param name="m"     value="1"    unit="kg"    desc="leg mass"/>
  <param name="I"     value="0.01" unit="kg m^2" desc="leg moment of inertia about its CoM"/>

  <world gravity="g" slope="gamma"/>

  <body name="hip">
    <joint name="xh" type="slide" axis="1 0"/>
    <joint name="yh" type="slide" axis="0 1"/>
    <body name="leg1">
      <joint name="phi1" type="hinge"/>
      <inertial mass="m" inertia="I" com="w, -c"/>
      <contact name="foot1" shape="circle" center="0, -(l-r)" radius="r" liftoff="fail"/>
    </body>
    <body name="leg2">
      <joint name="phi2" type="hinge"/>
      <inertial mass="m" inertia="I" com="w, -c"/>
      <contact name="foot2" shape="circle" center="0, -(l-r)" radius="r" liftoff="fail"/>
    </body>
  </body>

  <!-- The paper's four-level heel-strike test: the gap changed sign downward
       (the event itself), the stance leg has passed mid-stance, and the legs
       are spread (not the scuffing of a swing foot at mid-stance). -->
  <guard contact="foot2" when="0 > phi1 and phi2 - phi1 > 0.05"/>
  <guard contact="foot1" when="0 > phi2 and phi1 - phi2 > 0.05"/>
  <!-- Falls: the hip comes down to half the leg length. -->
  <fail name="fell-forward"  when="0.5*l > yh and 0 > phi1 + phi2"/>
  <fail name="fell-backward" when="0.5*l > yh and phi1 + phi2 >= 0"/>

  <!-- Table 2: leg 1 stands, leg 2 has just struck (both feet on the floor). -->
  <initial active="foot1">
    <coordinate name="phi1" value="0.2015" rate="-1.4052"/>
    <coordinate name="phi2" value="-phi1 + dphi" rate="-1.1205"/>
  </initial>
</model>
