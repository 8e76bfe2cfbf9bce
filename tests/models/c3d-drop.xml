<?xml version="1.0" encoding="UTF-8"?>
<!-- A spinning ball thrown onto the slope (tests/test_contact3d.c): as
     c3d-sphere.xml, but free at the start, above the floor, moving and
     spinning about all three axes.  It strikes (a plastic impact: the
     normal velocity and the slip of the contact point vanish; the impulse
     acts at the contact point, so the angular momentum about it is
     conserved) and rolls.  With its centre of mass off the centre (e > 0)
     and spinning fast, the mass swinging over the top pulls the ball off
     the floor: the contact force turns tensile and the ball lifts off
     (a foot on a swinging leg). -->
<model name="c3d-drop">
  <param name="g" value="9.81" unit="m/s^2"/>
  <param name="gamma" value="0.0731" unit="rad"/>
  <param name="m" value="1.37" unit="kg"/>
  <param name="R" value="0.213" unit="m"/>
  <param name="I" value="0.4*m*R^2" unit="kg m^2" desc="uniform ball"/>
  <param name="e" value="0" unit="m" desc="centre of mass off the ball's centre"/>
  <param name="w0" value="5.13" unit="rad/s" desc="initial rate of a (about z)"/>
  <param name="zd0" value="0.37" unit="m/s" desc="initial lateral speed"/>
  <param name="bd0" value="-3.31" unit="rad/s" desc="initial rate of b"/>
  <param name="cd0" value="2.23" unit="rad/s" desc="initial rate of c"/>
  <world gravity="g" slope="gamma" dim="3"/>
  <body name="ball">
    <joint name="x" type="slide" axis="1 0 0"/>
    <joint name="y" type="slide" axis="0 1 0"/>
    <joint name="z" type="slide" axis="0 0 1"/>
    <joint name="a" type="hinge" axis="0 0 1"/>
    <joint name="b" type="hinge" axis="1 0 0"/>
    <joint name="c" type="hinge" axis="0 1 0"/>
    <inertial mass="m" inertia="I I I" com="0 e 0"/>
    <contact name="foot" shape="sphere" center="0 0 0" radius="R"/>
  </body>
  <initial>
    <coordinate name="x" value="0.1" rate="0.73"/>
    <coordinate name="y" value="0.29" rate="-0.61"/>
    <coordinate name="z" value="-0.05" rate="zd0"/>
    <coordinate name="a" value="0.21" rate="w0"/>
    <coordinate name="b" value="-0.17" rate="bd0"/>
    <coordinate name="c" value="0.4" rate="cd0"/>
  </initial>
</model>
