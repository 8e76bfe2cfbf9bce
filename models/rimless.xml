<?xml version="1.0" encoding="UTF-8"?>
<!-- The rimless wheel: M. J. Coleman, A. Chatterjee and A. Ruina, "Motions of
     a rimless spoked wheel: a simple three-dimensional system with impacts",
     Dynamics and Stability of Systems 12(3):139-159, 1997 (its planar limit;
     also T. McGeer, "Passive dynamic walking", Int. J. Robotics Research
     9(2):62-82, 1990).

     One rigid body, the hub (slides xh, yh and a hinge theta), with its mass
     M at the centre, moment of inertia J about it (default J = 0, the
     literature's wheel: the mass matrix is singular, theta has no inertia,
     and the engine relies on the stance spoke's constraint to fix it) and
     n = 8 massless spokes of length l, ending in point feet
     (circles of radius 0) at the angles 2 pi k / n from the downward
     direction; the half-angle between spokes is alpha = pi / n.  The wheel
     rolls downhill, theta decreasing.

     Closed form (derived in doc/models.md): with eta = (M l^2 cos 2 alpha + J)
     / (M l^2 + J) the plastic impact keeps the angular momentum about the new
     foot, omega+ = eta omega-, and a step gains
     (1/2)(M l^2 + J)(omega-^2 - omega+^2) = 2 M g l sin(alpha) sin(gamma);
     the fixed point just after an impact is
         theta'* = -eta sqrt(K / (1 - eta^2)),   K = 4 M g l sin(alpha) sin(gamma) / (M l^2 + J),
     for J = 0: theta'* = -cot(2 alpha) sqrt(4 (g/l) sin(alpha) sin(gamma)),
     and the eigenvalue of the step map is eta^2 (J = 0: cos^2 2 alpha).

     Section: just after the impact of spoke s1 (the spoke ahead of the stance
     spoke s0).  The relabelling of a wheel is cyclic (spoke k+1 becomes
     spoke k and the hub angle shifts by 2 alpha), which pairwise swaps cannot
     express; it is not needed here because theta is not an independent
     variable: the section state has s0 enforced and s7 (behind) at zero gap,
     which fixes xh, yh and theta = alpha, and the only independent variable
     is theta'.  The swap s0/s1 makes the struck spoke the stance spoke.

     Initial state: theta = alpha (s0 ahead of the hub, s7 behind), theta' =
     -1.1 rad/s (the closed form at the defaults gives -1.0954). -->
<model name="rimless-wheel">
  <param name="g"     value="9.81" unit="m/s^2"  desc="gravity"/>
  <param name="gamma" value="0.08" unit="rad"    desc="slope angle"/>
  <param name="l"     value="1"    unit="m"      desc="spoke length"/>
  <param name="n"     value="8"    unit=""       desc="number of spokes (the contact list below has 8)"/>
  <param name="M"     value="1"    unit="kg"     desc="hub mass"/>
  <param name="J"     value="0"    unit="kg m^2" desc="hub moment of inertia (0: the literature's point-mass hub; the stance spoke fixes theta)"/>

  <world gravity="g" slope="gamma"/>

  <body name="hub">
    <joint name="xh" type="slide" axis="1 0"/>
    <joint name="yh" type="slide" axis="0 1"/>
    <joint name="theta" type="hinge"/>
    <inertial mass="M" inertia="J" com="0, 0"/>
    <contact name="s0" shape="circle" center="l*sin(0*2*pi/n), -l*cos(0*2*pi/n)" radius="0"/>
    <contact name="s1" shape="circle" center="l*sin(1*2*pi/n), -l*cos(1*2*pi/n)" radius="0"/>
    <contact name="s2" shape="circle" center="l*sin(2*2*pi/n), -l*cos(2*2*pi/n)" radius="0"/>
    <contact name="s3" shape="circle" center="l*sin(3*2*pi/n), -l*cos(3*2*pi/n)" radius="0"/>
    <contact name="s4" shape="circle" center="l*sin(4*2*pi/n), -l*cos(4*2*pi/n)" radius="0"/>
    <contact name="s5" shape="circle" center="l*sin(5*2*pi/n), -l*cos(5*2*pi/n)" radius="0"/>
    <contact name="s6" shape="circle" center="l*sin(6*2*pi/n), -l*cos(6*2*pi/n)" radius="0"/>
    <contact name="s7" shape="circle" center="l*sin(7*2*pi/n), -l*cos(7*2*pi/n)" radius="0"/>
  </body>

  <!-- The wheel rolls forward: a spoke strikes only with the hub ahead of
       the stance foot. -->
  <fail name="rolled-back" when="theta > 3*pi/n"/>
  <fail name="fell"        when="0.5*l*cos(pi/n) > yh"/>

  <section after="s1" independent="theta'">
    <swap a="s0" b="s1"/>
  </section>

  <initial active="s0" touching="s7">
    <coordinate name="theta" value="pi/n" rate="-1.1"/>
  </initial>
</model>
