<?xml version="1.0" encoding="UTF-8"?>
<!-- The simplest walking model of M. Garcia, A. Chatterjee, A. Ruina and
     M. Coleman, "The simplest walking model: stability, complexity, and
     scaling", ASME J. Biomech. Eng. 120(2):281-288, 1998.

     Two massless rigid legs of length l joined at a frictionless hip that
     carries a point mass M; a point mass m at each (point) foot; the feet
     are circles of radius 0.  Units g = l = M = 1, so times are in units of
     sqrt(l/g) and the paper's nondimensional angular rates are ours.  The
     paper's limit is beta = m/M -> 0; the engine needs a positive definite
     mass matrix (the foot masses give the hinges their inertia m l^2), so
     beta is a small positive parameter here (see doc/models.md for the
     convergence as beta -> 0).  Slope gamma = 0.009 rad.

     Coordinates as in models/compass.xml: x along the slope (downhill
     positive), y normal to it; xh, yh the hip, phi1, phi2 the absolute leg
     angles from the slope normal (positive: foot downhill).  The paper's
     stance angle theta is phi1, its inter-leg angle is phi1 - phi2.

     Initial state (the section point): the paper's long-period gait at
     gamma = 0.009, theta* = 0.20031, theta'* = -0.19983, and the swing leg
     rate after heel strike theta'*(1 - (1 - cos 2 theta*)) = theta'* cos 2 theta*
     = -0.1840 (the beta -> 0 impact law).  From it `mbd-run fixedpoint`
     converges to the gait (doc/models.md). -->
<model name="simplest-walker">
  <param name="g"     value="1"     unit="g"   desc="gravity (nondimensional)"/>
  <param name="gamma" value="0.009" unit="rad" desc="slope angle"/>
  <param name="l"     value="1"     unit="l"   desc="leg length (nondimensional)"/>
  <param name="M"     value="1"     unit="M"   desc="hip mass (nondimensional)"/>
  <param name="beta"  value="1e-6"  unit=""    desc="foot to hip mass ratio m/M (paper: beta -> 0)"/>

  <world gravity="g" slope="gamma"/>

  <body name="hip">
    <joint name="xh" type="slide" axis="1 0"/>
    <joint name="yh" type="slide" axis="0 1"/>
    <mass name="hipmass" mass="M" pos="0, 0"/>
    <body name="leg1">
      <joint name="phi1" type="hinge"/>
      <mass name="footmass1" mass="beta*M" pos="0, -l"/>
      <contact name="foot1" shape="circle" center="0, -l" radius="0" liftoff="fail"/>
    </body>
    <body name="leg2">
      <joint name="phi2" type="hinge"/>
      <mass name="footmass2" mass="beta*M" pos="0, -l"/>
      <contact name="foot2" shape="circle" center="0, -l" radius="0" liftoff="fail"/>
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
