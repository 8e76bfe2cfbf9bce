<?xml version="1.0" encoding="UTF-8"?>
<!-- The compass walker with round feet of Wisse & Schwab, "First steps in
     passive dynamic walking" (2005), in space: the two legs hang from a
     massless hip axle of width 2b whose centre is free in space (slides xh
     along the slope, yh normal to it, zh lateral; hinges yaw about the slope
     normal and roll about the heading), each leg on its own pitch hinge
     about the axle (phi1, phi2: the planar model's absolute leg angles when
     yaw = roll = 0).  The feet are tori: sagittal radius r (the paper's foot
     radius), lateral radius rho; they roll without slip on the slope
     (velocity-level rows), so xh and zh are cyclic.  Each leg's inertia is
     three principal moments: I about the axle (the paper's I), Ix about the
     leg's forward axis (lateral swinging), Iy about the leg itself.
     With b = 0 and a planar state it is models/compass.xml (tests/test_compass3d). -->
<model name="compass-round-feet-3d">
  <param name="g"     value="9.81" unit="m/s^2" desc="gravity"/>
  <param name="gamma" value="0.01" unit="rad"   desc="slope angle"/>
  <param name="l"     value="0.4"  unit="m"     desc="leg length"/>
  <param name="r"     value="0.1"  unit="m"     desc="foot radius in the sagittal plane"/>
  <param name="rho"   value="0.05" unit="m"     desc="foot radius across the leg (lateral), at most r"/>
  <param name="b"     value="0"    unit="m"     desc="half the hip width (each leg b from the axle's centre)"/>
  <param name="c"     value="0.1"  unit="m"     desc="CoM below the hip, along the leg"/>
  <param name="w"     value="0"    unit="m"     desc="CoM offset, perpendicular to the leg"/>
  <param name="m"     value="1"    unit="kg"    desc="leg mass"/>
  <param name="I"     value="0.01" unit="kg m^2" desc="leg moment of inertia about its CoM, about the axle (the paper's I)"/>
  <param name="Ix"    value="0.0103" unit="kg m^2" desc="leg moment about its forward axis (lateral swinging)"/>
  <param name="Iy"    value="0.0007" unit="kg m^2" desc="leg moment about its own long axis"/>

  <world gravity="g" slope="gamma" dim="3"/>

  <body name="axle">
    <joint name="xh"   type="slide" axis="1 0 0"/>
    <joint name="yh"   type="slide" axis="0 1 0"/>
    <joint name="zh"   type="slide" axis="0 0 1"/>
    <joint name="yaw"  type="hinge" axis="0 1 0"/>
    <joint name="roll" type="hinge" axis="1 0 0"/>
    <body name="leg1" pos="0, 0, b">
      <joint name="phi1" type="hinge" axis="0 0 1"/>
      <inertial mass="m" inertia="Ix Iy I" com="w, -c, 0"/>
      <contact name="foot1" shape="disc" center="0, -(l-r), 0" axis="0 0 1" radius="r - rho" tube="rho"
               liftoff="fail"/>
    </body>
    <body name="leg2" pos="0, 0, -b">
      <joint name="phi2" type="hinge" axis="0 0 1"/>
      <inertial mass="m" inertia="Ix Iy I" com="w, -c, 0"/>
      <contact name="foot2" shape="disc" center="0, -(l-r), 0" axis="0 0 1" radius="r - rho" tube="rho"
               liftoff="fail"/>
    </body>
  </body>

  <!-- the paper's heel-strike test, as in models/compass.xml -->
  <guard contact="foot2" when="0 > phi1 and phi2 - phi1 > 0.05"/>
  <guard contact="foot1" when="0 > phi2 and phi1 - phi2 > 0.05"/>
  <fail name="fell-forward"  when="0.5*l > yh and 0 > phi1 + phi2"/>
  <fail name="fell-backward" when="0.5*l > yh and phi1 + phi2 >= 0"/>

  <!-- Just after heel strike of foot2, relabelled so that leg 1 stands again:
       the legs swap, and the world is mirrored z -> -z (leg 2 was on the
       other side), which negates the lateral position and the yaw and roll
       angles with their rates. -->
  <section after="foot2" independent="phi1 yaw roll phi1' phi2' yaw' roll'"
           guess="0.15, 0, 0, -1, -1, 0, 0" negate="zh yaw roll">
    <swap a="phi1" b="phi2"/>
    <swap a="foot1" b="foot2"/>
  </section>

  <!-- Table 2's state of models/compass.xml, upright (yaw = roll = 0) -->
  <initial active="foot1" touching="foot2">
    <coordinate name="phi1" value="0.2015" rate="-1.4052"/>
    <coordinate name="phi2" value="-phi1"  rate="-1.1205"/>
  </initial>
</model>
