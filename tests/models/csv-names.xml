<?xml version="1.0" encoding="UTF-8"?>
<!-- tests/models/csv-names.xml — the compass walker (models/compass.xml)
     with names that CSV must quote (issue 21): a coordinate 'x,"h"', a
     contact 'foot1,"a"', a fail 'fell, "backward"' and an unused parameter
     's,"q"' (to sweep).  The CSV files of simulate, basin and sweep quote
     them per RFC 4180, and "resume" reads its own files back. -->
<model name="compass-csv-names">
  <param name="g"     value="9.81" unit="m/s^2" desc="gravity"/>
  <param name="gamma" value="0.01" unit="rad"   desc="slope angle"/>
  <param name="l"     value="0.4"  unit="m"     desc="leg length"/>
  <param name="r"     value="0.1"  unit="m"     desc="foot radius"/>
  <param name="c"     value="0.1"  unit="m"     desc="CoM below the hip, along the leg"/>
  <param name="w"     value="0"    unit="m"     desc="CoM offset, perpendicular to the leg"/>
  <param name="m"     value="1"    unit="kg"    desc="leg mass"/>
  <param name="I"     value="0.01" unit="kg m^2" desc="leg moment of inertia about its CoM"/>

  <param name="s,&quot;q&quot;" value="0.5" desc="unused: swept to test the CSV header"/>
  <world gravity="g" slope="gamma"/>

  <body name="hip">
    <joint name="x,&quot;h&quot;" type="slide" axis="1 0"/>
    <joint name="yh" type="slide" axis="0 1"/>
    <body name="leg1">
      <joint name="phi1" type="hinge"/>
      <inertial mass="m" inertia="I" com="w, -c"/>
      <contact name="foot1,&quot;a&quot;" shape="circle" center="0, -(l-r)" radius="r" liftoff="fail"/>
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
  <guard contact="foot1,&quot;a&quot;" when="0 > phi2 and phi1 - phi2 > 0.05"/>
  <!-- Falls: the hip comes down to half the leg length. -->
  <fail name="fell-forward"  when="0.5*l > yh and 0 > phi1 + phi2"/>
  <fail name="fell, &quot;backward&quot;" when="0.5*l > yh and phi1 + phi2 >= 0"/>

  <!-- Poincare section just after heel strike of foot2, mirrored so that
       leg 1 is the stance leg again.  The guess is the paper's starting point
       for Newton-Raphson (Section 3). -->
  <section after="foot2" independent="phi1 phi1' phi2'" guess="0.15, -1, -1">
    <swap a="phi1" b="phi2"/>
    <swap a="foot1,&quot;a&quot;" b="foot2"/>
  </section>

  <!-- Table 2: leg 1 stands, leg 2 has just struck (both feet on the floor). -->
  <initial active="foot1,&quot;a&quot;" touching="foot2">
    <coordinate name="phi1" value="0.2015" rate="-1.4052"/>
    <coordinate name="phi2" value="-phi1"  rate="-1.1205"/>
  </initial>
</model>
