<?xml version="1.0" encoding="UTF-8"?>
<!-- tests/test_slide.c: Coulomb sliding in a spatial model (not modelled) -->
<model name="bad-slide-spatial">
  <world gravity="9.81" slope="0.1" dim="3"/>
  <body name="block">
    <joint name="x" type="slide" axis="1 0 0"/>
    <joint name="y" type="slide" axis="0 1 0"/>
    <inertial mass="1" inertia="0.01 0.01 0.01"/>
    <contact name="foot" shape="circle" center="0, 0, 0" radius="0" mu="0.1" slide="coulomb"/>
  </body>
  <initial active="foot"/>
</model>
