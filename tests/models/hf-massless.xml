<?xml version="1.0" encoding="UTF-8"?>
<!-- tests/models/hf-massless.xml (tests/test_numfail): a double pendulum whose
     lower link has neither mass nor inertia, so the generalized mass matrix
     is singular in its coordinate 'phi2'; the compiler must refuse it and
     name the coordinate. -->
<model name="hf-massless">
  <param name="l" value="0.5"/>
  <world gravity="9.81" slope="0"/>
  <body name="upper">
    <joint name="phi1" type="hinge"/>
    <inertial mass="1" inertia="0.02" com="0, -l/2"/>
    <body name="lower" pos="0, -l">
      <joint name="phi2" type="hinge"/>
    </body>
  </body>
</model>
