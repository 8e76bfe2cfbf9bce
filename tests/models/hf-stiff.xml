<?xml version="1.0" encoding="UTF-8"?>
<!-- tests/models/hf-stiff.xml (tests/test_numfail): a pendulum held by a
     torsional spring of stiffness 1e30 N m/rad (period about 3e-15 s), so
     an adaptive explicit integrator asked for tight tolerances needs steps
     below its minimum step size. -->
<model name="hf-stiff">
  <param name="k" value="1e30"/>
  <world gravity="9.81" slope="0"/>
  <body name="link">
    <joint name="phi" type="hinge"/>
    <inertial mass="1" inertia="0.01" com="0, -0.5"/>
  </body>
  <spring name="s" body2="link" stiffness="k" rest="0"/>
  <initial>
    <coordinate name="phi" value="0.3" rate="0"/>
  </initial>
</model>
