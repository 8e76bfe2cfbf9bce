<?xml version="1.0" encoding="UTF-8"?>
<!-- tests/test_slide.c: slide="coulomb" without the friction coefficient -->
<model name="bad-slide-nomu">
  <world gravity="9.81" slope="0.1"/>
  <body name="block">
    <joint name="x" type="slide" axis="1 0"/>
    <joint name="y" type="slide" axis="0 1"/>
    <inertial mass="1" inertia="0.01"/>
    <contact name="foot" shape="circle" center="0, 0" radius="0" slide="coulomb"/>
  </body>
  <initial active="foot"/>
</model>
