<?xml version="1.0" encoding="UTF-8"?>
<!-- A spatial pendulum on two hinges (about y, then x) falling onto a joint stop
     (tests/cli/spatial.sh): a stop works in a spatial model as in a planar one. -->
<model name="spatial-stop">
  <world gravity="9.81" slope="0" dim="3"/>
  <body name="arm">
    <joint name="a" type="hinge" axis="0 1 0"/>
    <joint name="b" type="hinge" axis="1 0 0"/>
    <inertial mass="1" inertia="0.02 0.01 0.02" com="0 -0.5 0"/>
    <stop name="limit" joint="b" min="-0.2"/>
  </body>
  <initial>
    <coordinate name="a" value="0" rate="0.3"/>
    <coordinate name="b" value="0.5"/>
  </initial>
</model>
