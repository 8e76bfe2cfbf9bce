<?xml version="1.0" encoding="UTF-8"?>
<!-- tests/test_friction.c: an eccentric wheel rocking on a level floor (no
     impacts): a disc of radius R rolling without slip, its centre of mass e
     off the centre, started with the centre of mass below the centre
     (th = 0, no tangential force) and the rate w0: it rocks.  Its friction need |F_t|/F_n oscillates with interior maxima
     inside the integrator's steps; mu (the parameter mu_f) ends the run with
     the outcome slip where the need first crosses it. -->
<model name="friction-rocker">
  <param name="g"    value="9.81" unit="m/s^2"  desc="gravity"/>
  <param name="R"    value="0.3"  unit="m"      desc="disc radius"/>
  <param name="e"    value="0.12" unit="m"      desc="centre of mass off the centre"/>
  <param name="m"    value="2.385" unit="kg"    desc="mass"/>
  <param name="I"    value="0.031" unit="kg m^2" desc="moment of inertia about the centre of mass"/>
  <param name="w0"   value="-3"   unit="rad/s"  desc="initial rate"/>
  <param name="mu_f" value="10"   unit=""       desc="friction coefficient"/>

  <world gravity="g" slope="0"/>

  <body name="disc">
    <joint name="x" type="slide" axis="1 0"/>
    <joint name="y" type="slide" axis="0 1"/>
    <joint name="th" type="hinge"/>
    <inertial mass="m" inertia="I" com="0, -e"/>
    <contact name="rim" shape="circle" center="0, 0" radius="R" liftoff="fail" mu="mu_f"/>
  </body>

  <initial active="rim">
    <coordinate name="th" value="0" rate="w0"/>
  </initial>
</model>
