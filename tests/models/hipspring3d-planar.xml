<?xml version="1.0" encoding="UTF-8"?>
<!-- models/hipspring.xml written as a spatial model, as
     tests/models/compass3d-planar.xml writes models/compass.xml: every
     hinge about "0 0 1", the inertia as principal moments "Ix Iy I" (Ix = I:
     a leg is a slender body across which both moments are I, which keeps
     them a rigid body's when I is set small), and the torsional hip spring
     of stiffness k between the legs.  A sagittal-plane walker in space: its
     tapes are the planar ones, so that mbd-run sweep over k with I = 0.001
     finds the Neimark-Sacker bifurcation of models/hipspring.xml
     (tests/cli/spatial_cmds.sh). -->
<model name="compass-hipspring-3d">
  <param name="g"     value="9.81" unit="m/s^2" desc="gravity"/>
  <param name="gamma" value="0.01" unit="rad"   desc="slope angle"/>
  <param name="l"     value="0.4"  unit="m"     desc="leg length"/>
  <param name="r"     value="0.1"  unit="m"     desc="foot radius"/>
  <param name="c"     value="0.1"  unit="m"     desc="CoM below the hip, along the leg"/>
  <param name="w"     value="0"    unit="m"     desc="CoM offset, perpendicular to the leg"/>
  <param name="m"     value="1"    unit="kg"    desc="leg mass"/>
  <param name="I"     value="0.01" unit="kg m^2" desc="leg moment of inertia about its CoM"/>
  <param name="Ix"    value="I" unit="kg m^2" desc="leg moment about its own x axis"/>
  <param name="k"     value="0.2"  unit="N m/rad" desc="hip spring stiffness"/>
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

  <spring name="hipspring" body1="leg1" body2="leg2" stiffness="k" rest="0"/>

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
