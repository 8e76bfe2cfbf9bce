<?xml version="1.0" encoding="UTF-8"?>
<!-- models/compass.xml written as a spatial model (tests/test_spatial.c):
     three-component vectors, the inertia as principal moments "Ix Iy I"
     and every hinge about "0 0 1".  A sagittal-plane walker needs no
     lateral coordinate; its frames stay planar, so it must build the same
     equations (tape size) and the same fixed point as compass.xml. -->
<model name="compass-round-feet-3d">
  <param name="g"     value="9.81" unit="m/s^2" desc="gravity"/>
  <param name="gamma" value="0.01" unit="rad"   desc="slope angle"/>
  <param name="l"     value="0.4"  unit="m"     desc="leg length"/>
  <param name="r"     value="0.1"  unit="m"     desc="foot radius"/>
  <param name="c"     value="0.1"  unit="m"     desc="CoM below the hip, along the leg"/>
  <param name="w"     value="0"    unit="m"     desc="CoM offset, perpendicular to the leg"/>
  <param name="m"     value="1"    unit="kg"    desc="leg mass"/>
  <param name="I"     value="0.01" unit="kg m^2" desc="leg moment of inertia about its CoM"/>
  <param name="Ix"    value="0.0103" unit="kg m^2" desc="leg moment about its own x axis"/>
  <param name="Iy"    value="0.0007" unit="kg m^2" desc="leg moment about its own y axis (along the leg)"/>

  <world gravity="g" slope="gamma" dim="3"/>

  <body name="hip">
    <joint name="xh" type="slide" axis="1 0 0"/>
    <joint name="yh" type="slide" axis="0 1 0"/>
    <body name="leg1">
      <joint name="phi1" type="hinge" axis="0 0 1"/>
      <inertial mass="m" inertia="Ix Iy I" com="w, -c, 0.05"/>
      <contact name="foot1" shape="circle" center="0, -(l-r), 0.05" radius="r" liftoff="fail"/>
    </body>
    <body name="leg2">
      <joint name="phi2" type="hinge" axis="0 0 1"/>
      <inertial mass="m" inertia="Ix Iy I" com="w, -c, -0.05"/>
      <contact name="foot2" shape="circle" center="0, -(l-r), -0.05" radius="r" liftoff="fail"/>
    </body>
  </body>

  <guard contact="foot2" when="0 > phi1 and phi2 - phi1 > 0.05"/>
  <guard contact="foot1" when="0 > phi2 and phi1 - phi2 > 0.05"/>
  <fail name="fell-forward"  when="0.5*l > yh and 0 > phi1 + phi2"/>
  <fail name="fell-backward" when="0.5*l > yh and phi1 + phi2 >= 0"/>

  <section after="foot2" independent="phi1 phi1' phi2'" guess="0.15, -1, -1">
    <swap a="phi1" b="phi2"/>
    <swap a="foot1" b="foot2"/>
  </section>

  <initial active="foot1" touching="foot2">
    <coordinate name="phi1" value="0.2015" rate="-1.4052"/>
    <coordinate name="phi2" value="-phi1"  rate="-1.1205"/>
  </initial>
</model>
