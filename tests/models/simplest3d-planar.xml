<?xml version="1.0" encoding="UTF-8"?>
<!-- models/simplest.xml (Garcia, Chatterjee, Ruina & Coleman 1998)
     written as a spatial model, as tests/models/compass3d-planar.xml writes
     models/compass.xml: three-component vectors, the slides along "1 0 0"
     and "0 1 0", every hinge about "0 0 1".  A sagittal-plane walker in
     space builds the planar tapes, so that mbd-run sweep over gamma finds
     the simplest walker's flip near gamma = 0.01509 and its period-2 branch
     (tests/cli/spatial_cmds.sh). -->
<model name="simplest-walker-3d">
  <param name="g"     value="1"     unit="g"   desc="gravity (nondimensional)"/>
  <param name="gamma" value="0.009" unit="rad" desc="slope angle"/>
  <param name="l"     value="1"     unit="l"   desc="leg length (nondimensional)"/>
  <param name="M"     value="1"     unit="M"   desc="hip mass (nondimensional)"/>
  <param name="beta"  value="1e-6"  unit=""    desc="foot to hip mass ratio m/M (paper: beta -> 0)"/>

  <world gravity="g" slope="gamma" dim="3"/>

  <body name="hip">
    <joint name="xh" type="slide" axis="1 0 0"/>
    <joint name="yh" type="slide" axis="0 1 0"/>
    <mass name="hipmass" mass="M" pos="0, 0, 0"/>
    <body name="leg1">
      <joint name="phi1" type="hinge" axis="0 0 1"/>
      <mass name="footmass1" mass="beta*M" pos="0, -l, 0"/>
      <contact name="foot1" shape="circle" center="0, -l, 0" radius="0" liftoff="fail"/>
    </body>
    <body name="leg2">
      <joint name="phi2" type="hinge" axis="0 0 1"/>
      <mass name="footmass2" mass="beta*M" pos="0, -l, 0"/>
      <contact name="foot2" shape="circle" center="0, -l, 0" radius="0" liftoff="fail"/>
    </body>
  </body>

  <!-- Heel strike counts only with the stance leg past mid-stance and the
       legs spread: the paper's swing foot passes through the floor near
       mid-stance (foot scuffing is ignored in the model). -->
  <guard contact="foot2" when="0 > phi1 and phi2 - phi1 > 0.05"/>
  <guard contact="foot1" when="0 > phi2 and phi1 - phi2 > 0.05"/>
  <fail name="fell-forward"  when="0.5*l > yh and 0 > phi1 + phi2"/>
  <fail name="fell-backward" when="0.5*l > yh and phi1 + phi2 >= 0"/>

  <section after="foot2" independent="phi1 phi1' phi2'">
    <swap a="phi1" b="phi2"/>
    <swap a="foot1" b="foot2"/>
  </section>

  <initial active="foot1" touching="foot2">
    <coordinate name="phi1" value="0.20031" rate="-0.19983"/>
    <coordinate name="phi2" value="-phi1"   rate="-0.18400"/>
  </initial>
</model>
