<?xml version="1.0"?><!-- tests/models/bad-reserved-pi.xml: a parameter named pi (line 4), which every expression would read as the constant 3.14159... (tests/cli/bad_input.sh) -->
<model name="bad-input">
  <param name="g" value="9.81"/>
  <param name="pi" value="2"/>
  <param name="m" value="1.13"/> <param name="I" value="0.0117"/>
  <world gravity="g*pi/2" slope="0.013"/>
  <body name="hip">
    <joint name="xh" type="slide" axis="1 0"/>
    <joint name="yh" type="slide" axis="0 1"/>
    <body name="leg1">
      <joint name="phi1" type="hinge"/>
      <inertial mass="m" inertia="I" com="0, -0.1"/>
      <contact name="foot1" shape="circle" center="0, -0.3" radius="0.1"/>
    </body>
    <body name="leg2">
      <joint name="phi2" type="hinge"/>
      <inertial mass="m" inertia="I" com="0, -0.1"/>
      <contact name="foot2" shape="circle" center="0, -0.3" radius="0.1"/>
    </body>
  </body>
  <section after="foot2" independent="phi1 phi1' phi2'">
    <swap a="phi1" b="phi2"/>
  </section>
</model>
