<?xml version="1.0" encoding="UTF-8"?>
<!-- The compass walker with round feet of Wisse & Schwab, "First steps in
     passive dynamic walking" (2005, Table 1), with a torsional spring of
     stiffness k between the legs (rest angle 0: it pulls the legs
     together).  Wisse & Schwab discuss such a hip spring as a way to speed up
     the swing leg (see also M. Wisse, A. L. Schwab, F. C. T. van der Helm,
     "Passive dynamic walking model with upper body", Robotica 22, 2004, and
     A. D. Kuo, "A simple model of bipedal walking predicts the preferred
     speed-step length relation", J. Biomech. Eng. 123, 2001).  k = 0 is
     models/compass.xml.  The default k = 0.2 N m/rad is our choice.

     Coordinates as in models/compass.xml.  Initial state: the fixed point at
     the default stiffness, rounded (phi1 = 0.1947, phi1' = -1.4302,
     phi2' = -1.1541). -->
<model name="compass-hipspring">
  <param name="g"     value="9.81" unit="m/s^2"  desc="gravity"/>
  <param name="gamma" value="0.01" unit="rad"    desc="slope angle"/>
  <param name="l"     value="0.4"  unit="m"      desc="leg length"/>
  <param name="r"     value="0.1"  unit="m"      desc="foot radius"/>
  <param name="c"     value="0.1"  unit="m"      desc="CoM below the hip, along the leg"/>
  <param name="w"     value="0"    unit="m"      desc="CoM offset, perpendicular to the leg"/>
  <param name="m"     value="1"    unit="kg"     desc="leg mass"/>
  <param name="I"     value="0.01" unit="kg m^2" desc="leg moment of inertia about its CoM"/>
  <param name="k"     value="0.2"  unit="N m/rad" desc="hip spring stiffness"/>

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

  <spring name="hipspring" body1="leg1" body2="leg2" stiffness="k" rest="0"/>

  <guard contact="foot2" when="0 > phi1 and phi2 - phi1 > 0.05"/>
  <guard contact="foot1" when="0 > phi2 and phi1 - phi2 > 0.05"/>
  <fail name="fell-forward"  when="0.5*l > yh and 0 > phi1 + phi2"/>
  <fail name="fell-backward" when="0.5*l > yh and phi1 + phi2 >= 0"/>

  <section after="foot2" independent="phi1 phi1' phi2'">
    <swap a="phi1" b="phi2"/>
    <swap a="foot1" b="foot2"/>
  </section>

  <initial active="foot1" touching="foot2">
    <coordinate name="phi1" value="0.1947" rate="-1.4302"/>
    <coordinate name="phi2" value="-phi1"  rate="-1.1541"/>
  </initial>
</model>
