<?xml version="1.0"?>
<model name="bad">
  <param name="l" value="0.4"/>
  <world gravity="9.81" slope="0.01"/>
  <body name="hip">
    <inertial mass="1" inertia="0.1"/>
    <joint name="x" type="hinge"/>
    <inertial mass="2" inertia="0.2"/>
  </body>
</model>
