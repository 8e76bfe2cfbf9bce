<?xml version="1.0"?>
<!-- tests/models/lin-wheel.xml — a wheel of radius R rolling on the floor
     (no slope), carried by a hub (slides x, y) through a slide s along the
     floor: the contact's rolling row is x + s + R theta, so its rate row
     x' + s' + R theta' can be solved for s' or for theta'.  <initial> gives
     theta' (the wheel's rate, the speed): with x' chosen as a state rate,
     linearize solves the rolling row for s' and holds theta'
     (tests/test_linear.c). -->
<model name="lin-wheel">
  <param name="g"  value="9.81"/>
  <param name="m"  value="2.31"/>
  <param name="mw" value="0.87"/>
  <param name="Iw" value="0.113"/>
  <param name="R"  value="1.7"/>
  <world gravity="g" slope="0"/>
  <body name="hub">
    <joint name="x" type="slide" axis="1 0"/>
    <joint name="y" type="slide" axis="0 1"/>
    <inertial mass="m" inertia="0.05" com="0, 0"/>
    <body name="carriage">
      <joint name="s" type="slide" axis="1 0"/>
      <body name="wheel">
        <joint name="theta" type="hinge"/>
        <inertial mass="mw" inertia="Iw" com="0, 0"/>
        <contact name="tyre" shape="circle" center="0, 0" radius="R" liftoff="fail"/>
      </body>
    </body>
  </body>
  <initial active="tyre">
    <coordinate name="theta" value="0" rate="-1.3"/>
  </initial>
</model>
