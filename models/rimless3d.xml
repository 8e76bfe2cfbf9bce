<?xml version="1.0" encoding="UTF-8"?>
<!-- The rimless spoked wheel in 3D: M. J. Coleman, A. Chatterjee and
     A. Ruina, "Motions of a rimless spoked wheel: a simple three-dimensional
     system with impacts", Dynamics and Stability of Systems 12(3):139-159,
     1997.  Its planar limit is models/rimless.xml.

     One rigid body, the hub, free in space: slides xh, yh, zh (x downhill
     along the slope, y the slope normal, z = x × y lateral), then the
     heading psi (a hinge about the slope normal y), the lean phi (about the
     heading direction x: phi > 0 tips the top of the wheel towards +z) and
     the wheel's rotation theta (about the wheel's axis z; rolling downhill
     is theta decreasing).  The mass M sits at the hub, with the polar moment
     C (about the wheel's axis) and the diametral moment A (about any
     diameter); A > 0 is needed (the wheel turning about its stance spoke has
     no other inertia).  The defaults are n uniform spokes of mass M/n each,
     C = M l^2/3, A = C/2: a flat wheel, A + A = C (the triangle inequality
     holds with equality).

     The spokes are point feet (pins: a spoke that strikes sticks, no slip;
     the strike is plastic) at the angles 2 pi k / n from the downward
     direction in the wheel's plane, k = 0 (s0), k = 1 .. 8 ahead (s1 .. s8,
     downhill) and k = -1 .. -7 behind (b1 .. b7).  n is a parameter from 3
     to 16: a spoke that the wheel does not have (s_k for 2 k > n, b_k for
     2 k >= n) has length 0 and sits at the hub, which never reaches the
     floor before the 'fell' failure ends the run; any other n is refused at
     the start by the 'bad-n' failure.

     Section: just after the impact of s1 (the spoke ahead), swapping s0 and
     s1, so that the struck spoke is the stance spoke again; with s0 pinned
     and b1 touching, the completion solves xh, yh, zh (from the pin, at its
     footholds) and theta = pi/n (the chord between the two feet lies on the
     floor whatever the heading and the lean), so the cyclic relabelling of
     the spokes (spoke k+1 becomes spoke k, theta shifts by 2 pi/n) is done
     by the completion.  Independent: the heading, the lean, and the rates
     theta', psi', phi' (the hub's velocity is fixed by the pin).  The
     position along the slope and across it are not section variables: they
     are the footholds, carried from step to step.

     Upright downhill rolling (psi = phi = 0) is the planar wheel with
     J = C: theta'* = -eta sqrt(K/(1 - eta^2)), eta = (M l^2 cos(2 pi/n) + C)
     / (M l^2 + C), K = 4 M g l sin(pi/n) sin(gamma) / (M l^2 + C)
     (doc/models.md); tests/test_rimless3d checks it. -->
<model name="rimless-wheel-3d">
  <param name="g"     value="9.81"     unit="m/s^2"  desc="gravity"/>
  <param name="gamma" value="0.08"     unit="rad"    desc="slope angle"/>
  <param name="l"     value="1"        unit="m"      desc="spoke length"/>
  <param name="n"     value="8"        unit=""       desc="number of spokes, an integer from 3 to 16"/>
  <param name="M"     value="1"        unit="kg"     desc="mass"/>
  <param name="C"     value="M*l^2/3"  unit="kg m^2" desc="polar moment of inertia (about the wheel's axis, through the hub)"/>
  <param name="A"     value="C/2"      unit="kg m^2" desc="diametral moment of inertia (about a diameter, through the hub)"/>

  <world gravity="g" slope="gamma" dim="3"/>

  <body name="hub">
    <joint name="xh" type="slide" axis="1 0 0"/>
    <joint name="yh" type="slide" axis="0 1 0"/>
    <joint name="zh" type="slide" axis="0 0 1"/>
    <joint name="psi" type="hinge" axis="0 1 0"/>
    <joint name="phi" type="hinge" axis="1 0 0"/>
    <joint name="theta" type="hinge" axis="0 0 1"/>
    <inertial mass="M" inertia="A A C" com="0, 0, 0"/>
    <contact name="s0" shape="point" center="0, -l, 0"/>
    <contact name="s1" shape="point" center="l*sin(1*2*pi/n), -l*cos(1*2*pi/n), 0"/>
    <contact name="s2" shape="point" center="if(n >= 4, 1, 0)*l*sin(2*2*pi/n), -if(n >= 4, 1, 0)*l*cos(2*2*pi/n), 0"/>
    <contact name="s3" shape="point" center="if(n >= 6, 1, 0)*l*sin(3*2*pi/n), -if(n >= 6, 1, 0)*l*cos(3*2*pi/n), 0"/>
    <contact name="s4" shape="point" center="if(n >= 8, 1, 0)*l*sin(4*2*pi/n), -if(n >= 8, 1, 0)*l*cos(4*2*pi/n), 0"/>
    <contact name="s5" shape="point" center="if(n >= 10, 1, 0)*l*sin(5*2*pi/n), -if(n >= 10, 1, 0)*l*cos(5*2*pi/n), 0"/>
    <contact name="s6" shape="point" center="if(n >= 12, 1, 0)*l*sin(6*2*pi/n), -if(n >= 12, 1, 0)*l*cos(6*2*pi/n), 0"/>
    <contact name="s7" shape="point" center="if(n >= 14, 1, 0)*l*sin(7*2*pi/n), -if(n >= 14, 1, 0)*l*cos(7*2*pi/n), 0"/>
    <contact name="s8" shape="point" center="if(n >= 16, 1, 0)*l*sin(8*2*pi/n), -if(n >= 16, 1, 0)*l*cos(8*2*pi/n), 0"/>
    <contact name="b1" shape="point" center="l*sin(-1*2*pi/n), -l*cos(-1*2*pi/n), 0"/>
    <contact name="b2" shape="point" center="if(n > 4, 1, 0)*l*sin(-2*2*pi/n), -if(n > 4, 1, 0)*l*cos(-2*2*pi/n), 0"/>
    <contact name="b3" shape="point" center="if(n > 6, 1, 0)*l*sin(-3*2*pi/n), -if(n > 6, 1, 0)*l*cos(-3*2*pi/n), 0"/>
    <contact name="b4" shape="point" center="if(n > 8, 1, 0)*l*sin(-4*2*pi/n), -if(n > 8, 1, 0)*l*cos(-4*2*pi/n), 0"/>
    <contact name="b5" shape="point" center="if(n > 10, 1, 0)*l*sin(-5*2*pi/n), -if(n > 10, 1, 0)*l*cos(-5*2*pi/n), 0"/>
    <contact name="b6" shape="point" center="if(n > 12, 1, 0)*l*sin(-6*2*pi/n), -if(n > 12, 1, 0)*l*cos(-6*2*pi/n), 0"/>
    <contact name="b7" shape="point" center="if(n > 14, 1, 0)*l*sin(-7*2*pi/n), -if(n > 14, 1, 0)*l*cos(-7*2*pi/n), 0"/>
  </body>

  <fail name="bad-n"       when="n > 16 or 3 > n or abs(sin(pi*n)) > 1e-9"/>
  <fail name="rolled-back" when="theta > 3*pi/n"/>
  <fail name="fell"        when="0.5*l*cos(pi/n) > yh"/>

  <section after="s1" independent="psi phi theta' psi' phi'">
    <swap a="s0" b="s1"/>
  </section>

  <initial active="s0" touching="b1">
    <coordinate name="theta" value="pi/n" rate="-1.1"/>
  </initial>
</model>
