<?xml version="1.0" encoding="UTF-8"?>
<!-- The compass walker with round feet of Wisse & Schwab, "First steps in
     passive dynamic walking" (CLAWAR 2004 / 2005), extended by a point mass
     M at the hip.  With M = 0 (and the other parameters at their defaults,
     which are the paper's Table 1) it is models/compass.xml.  Every
     parameter of the leg is one:	 mass m, inertia I about its CoM, length l,
     CoM c below the hip along the leg and w perpendicular to it, foot
     radius r.  The default hip mass M = 0.2 kg is our choice (above about M = 0.25 kg
     Newton from this guess finds an unstable gait instead; see doc/models.md).

     Coordinates as in models/compass.xml.  Initial state: the fixed point at the default parameters, rounded
     (phi1 = 0.2065, phi1' = -1.3885, phi2' = -1.0999); the paper's Table 2
     (0.2015, -1.4052, -1.1205) converges to the same gait. -->
<model name="roundfoot-hipmass">
  <param name="g"     value="9.81" unit="m/s^2" desc="gravity"/>
  <param name="gamma" value="0.01" unit="rad"   desc="slope angle"/>
  <param name="l"     value="0.4"  unit="m"     desc="leg length"/>
  <param name="r"     value="0.1"  unit="m"     desc="foot radius"/>
  <param name="c"     value="0.1"  unit="m"     desc="leg CoM below the hip, along the leg"/>
  <param name="w"     value="0"    unit="m"     desc="leg CoM offset, perpendicular to the leg"/>
  <param name="m"     value="1"    unit="kg"    desc="leg mass"/>
  <param name="I"     value="0.01" unit="kg m^2" desc="leg moment of inertia about its CoM"/>
  <param name="M"     value="0.2"  unit="kg"    desc="hip point mass"/>

  <world gravity="g" slope="gamma"/>

  <body name="hip">
    <joint name="xh" type="slide" axis="1 0"/>
    <joint name="yh" type="slide" axis="0 1"/>
    <mass name="hipmass" mass="M" pos="0, 0"/>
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

  <guard contact="foot2" when="0 > phi1 and phi2 - phi1 > 0.05"/>
  <guard contact="foot1" when="0 > phi2 and phi1 - phi2 > 0.05"/>
  <fail name="fell-forward"  when="0.5*l > yh and 0 > phi1 + phi2"/>
  <fail name="fell-backward" when="0.5*l > yh and p/>hi1 + phi2 >= 0"/>

  <section after="foot2" independent="phi1 phi1' phi2'">
    <swap a="phi1" b="phi2"/>
    <swap a="foot1" b="foot2"/>
  </section>

  <initial active="foot1" touching="foot2">
    <coordinate name="phi1" value="0.2065" rate="-1.3885"/>
    <coordinate name="phi2" value="-phi1"  rate="-1.0999"/>
  </initial>
</model>
