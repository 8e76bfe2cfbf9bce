<?xml version="1.0" encoding="UTF-8"?>
<!-- The compass walker with round feet of Wisse & Schwab, "First steps in
     passive dynamic walking" (2005), with legs that differ: each leg has its
     own mass, CoM position (c along the leg, w perpendicular to it) and
     inertia.  The defaults make leg 2 10 % heavier, its CoM 1 cm lower and
     its inertia 10 % larger than the paper's leg (leg 1 is the paper's).
     With unequal legs the mirror relabelling of one step is not a symmetry:
     analyse the gait with the two-step map,

         mbd-run fixedpoint models/asymmetric.xml, option map-steps 2
     (the exact command line is in doc/models.md)

     (for an even number of steps no relabelling is applied; the section
     point is "just after heel strike of foot 1", and the two steps end with
     the strikes of foot 2 and then foot 1).  The swaps below only name the
     contact that strikes on the second step.

     Initial state: the two-step fixed point at the defaults, rounded
     (phi1 = 0.1957, phi1' = -1.4036, phi2' = -1.1935). -->
<model name="asymmetric-compass">
  <param name="g"     value="9.81"  unit="m/s^2"  desc="gravity"/>
  <param name="gamma" value="0.01"  unit="rad"    desc="slope angle"/>
  <param name="l"     value="0.4"   unit="m"      desc="leg length (both legs)"/>
  <param name="r"     value="0.1"   unit="m"      desc="foot radius (both legs)"/>
  <param name="m1"    value="1"     unit="kg"     desc="mass of leg 1"/>
  <param name="c1"    value="0.1"   unit="m"      desc="CoM of leg 1 below the hip"/>
  <param name="w1"    value="0"     unit="m"      desc="CoM offset of leg 1"/>
  <param name="I1"    value="0.01"  unit="kg m^2" desc="inertia of leg 1 about its CoM"/>
  <param name="m2"    value="1.1"   unit="kg"     desc="mass of leg 2"/>
  <param name="c2"    value="0.11"  unit="m"      desc="CoM of leg 2 below the hip"/>
  <param name="w2"    value="0"     unit="m"      desc="CoM offset of leg 2"/>
  <param name="I2"    value="0.011" unit="kg m^2" desc="inertia of leg 2 about its CoM"/>

  <world gravity="g" slope="gamma"/>

  <body name="hip">
    <joint name="xh" type="slide" axis="1 0"/>
    <joint name="yh" type="slide" axis="0 1"/>
    <body name="leg1">
      <joint name="phi1" type="hinge"/>
      <inertial mass="m1" inertia="I1" com="w1, -c1"/>
      <contact name="foot1" shape="circle" center="0, -(l-r)" radius="r" liftoff="fail"/>
    </body>
    <body name="leg2">
      <joint name="phi2" type="hinge"/>
      <inertial mass="m2" inertia="I2" com="w2, -c2"/>
      <contact name="foot2" shape="circle" center="0, -(l-r)" radius="r" liftoff="fail"/>
    </body>
  </body>

  <guard contact="foot2" when="0 > phi1 and phi2 - phi1 > 0.05"/>
  <guard contact="foot1" when="0 > phi2 and phi1 - phi2 > 0.05"/>
  <fail name="fell-forward"  when="0.5*l > yh and 0 > phi1 + phi2"/>
  <fail name="fell-backward" when="0.5*l > yh and phi1 + phi2 >= 0"/>

  <section after="foot2" independent="phi1 phi1' phi2'">
    <swap a="phi1" b="phi2"/>
    <swap a="foot1" b="foot2"/>
  </section>

  <initial active="foot1" touching="foot2">
    <coordinate name="phi1" value="0.1957" rate="-1.4036"/>
    <coordinate name="phi2" value="-phi1"  rate="-1.1935"/>
  </initial>
</model>
