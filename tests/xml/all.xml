<?xml version="1.0" encoding="UTF-8"?>
<!-- every element and attribute of the format; tests/test_xml.c checks each field -->
<model name=" kneed walker ">
  <param name="g" value="9.81" unit="m/s^2" desc="gravity"/>
  <param name="gamma" value=" 0.0385 " unit="" desc=""/>
  <world gravity="g" slope="gamma"/>
  <?ignored processing instruction?>
  <body name="hip" pos="2.385 , -(0.5*(l - r))">
    <joint name="xh" type="slide" axis="cos(gamma) sin(gamma)"/>
    <joint name="yh" type="slide" axis=" 0,1 "/>
    <mass mass="mh" pos="0.125 -(a,b)"/>
    <body name="thigh">
      <joint name="phi1" type="hinge"/>
      <inertial name="thighmass" mass="m1" inertia="I1" com="w1, -c1"/>
      <mass name="knee_cap" mass="0.0625"/>
      <body name="shank" pos="0, -l1">
        <joint name="k1" type="hinge"/>
        <inertial mass="m2" inertia="I2"/>
        <contact name="foot1" shape="circle" center="0, -(l2-r)" radius="r"/>
        <stop name="knee1" joint="k1" max="0" liftoff="release"/>
      </body>
      <stop name="hipstop" joint="phi1" min="-1.25" liftoff="fail"/>
    </body>
    <contact name="seat" shape="circle" center="0 0" radius="0" liftoff="fail"/>
  </body>
  <spring name="s1" body1="thigh" body2="shank" stiffness="k" damping="d" rest="0.3"/>
  <spring name="s2" body2="thigh" stiffness="k2"/>
  <torque name="t1" body="shank" value="-0.75*sin(t)"/>
  <guard contact="foot1" when="0 &gt; phi1 and not (k1 &lt; -0.1) &amp;&amp; yh >= 0"/>
  <fail name="fell" when="0.5*l > yh"/>
  <fail name="stuck" when="xh >= 10"/>
  <section after="foot1" independent="  phi1  phi1'
      k1' ">
    <swap a="phi1" b="k1"/>
  </section>
  <initial active="foot1  knee1" touching="seat">
    <coordinate name="phi1" value="0.2015" rate="-1.4052"/>
    <coordinate name="k1"/>
    <coordinate name="xh" rate="0.5"/>
  </initial>
</model>
