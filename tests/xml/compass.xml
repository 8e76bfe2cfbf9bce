<?xml version="1.0"?>
<model name="compass-round-feet">
  <param name="g" value="9.81" unit="m/s^2" desc="gravity"/>
  <param name="gamma" value="0.01" unit="rad" desc="slope angle"/>
  <param name="l" value="0.4"/> <param name="r" value="0.1"/> <param name="c" value="0.1"/>
  <param name="w" value="0"/> <param name="m" value="1"/> <param name="I" value="0.01"/>
  <world gravity="g" slope="gamma"/>
  <body name="hip">
    <joint name="xh" type="slide" axis="1 0"/>
    <joint name="yh" type="slide" axis="0 1"/>
    <mass name="hipmass" mass="0" pos="0, 0"/>
    <body name="leg1">
      <joint name="phi1" type="hinge"/>
      <inertial mass="m" inertia="I" com="w, -c"/>
      <contact name="foot1" shape="circle" center="0, -(l-r)" radius="r" liftoff="fail"/>
    </body>
    <body name="leg2" pos="0, 0">
      <joint name="phi2" type="hinge"/>
      <inertial mass="m" inertia="I" com="w, -c"/>
      <contact name="foot2" shape="circle" center="0, -(l-r)" radius="r" liftoff="fail"/>
    </body>
  </body>
  <spring name="hipspring" body1="leg1" body2="leg2" stiffness="0" damping="0" rest="0"/>
  <torque name="ankle" body="leg1" value="0"/>
  <guard contact="foot2" when="0 > phi1 and phi2 - phi1 > 0.05"/>
  <guard contact="foot1" when="0 > phi2 and phi1 - phi2 > 0.05"/>
  <fail name="fell" when="0.5*l > yh"/>
  <section after="foot2" independent="phi1 phi1' phi2'">
    <swap a="phi1" b="phi2"/>
    <swap a="foot1" b="foot2"/>
  </section>
  <initial active="foot1" touching="foot2">
    <coordinate name="phi1" value="0.2015" rate="-1.4052"/>
    <coordinate name="phi2" value="-phi1" rate="-1.1205"/>
  </initial>
</model>
