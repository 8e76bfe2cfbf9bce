<?xml version="1.0" encoding="UTF-8"?>
<!-- Spatial joints in every combination the compiler distinguishes
     (tests/test_spatial.c): a hinge about -z (the planar fast path
     subtracts it from the angle), a hinge about x that leaves the plane,
     a slide along a tilted axis in a rotated frame, a hinge about z after
     that (R Rz(q)), point masses, a full tensor and a spring on the slide. -->
<model name="spatial-slider">
  <param name="g" value="9.81" unit="m/s^2"/>
  <param name="gamma" value="0.0437" unit="rad"/>
  <world gravity="g" slope="gamma" dim="3"/>
  <body name="arm" pos="0.021, 0.013, 0.007">
    <joint name="a" type="hinge" axis="0 0 -1"/>
    <joint name="b" type="hinge" axis="1 0 0"/>
    <inertial mass="0.73" inertia="0.0213 0.0041 0.0199" com="0.011, -0.213, 0.017"/>
    <body name="slider" pos="0.004, -0.31, 0.0">
      <joint name="s" type="slide" axis="0.48 -0.6 0.64"/>
      <inertial mass="0.41" inertia="0.0031 0.0027 0.0022 0.0003 -0.0002 0.0001" com="0.013, 0.007, -0.011"/>
      <body name="wheel" pos="0, -0.05, 0.02">
        <joint name="c" type="hinge" axis="0 0 1"/>
        <inertial mass="0.29" inertia="0.0011 0.0013 0.0019" com="0.031, 0, 0.009"/>
        <mass name="bob" mass="0.057" pos="0.08, -0.02, 0.013"/>
      </body>
    </body>
  </body>
  <spring name="telescope" joint="s" stiffness="37.1" rest="0.071"/>
</model>
