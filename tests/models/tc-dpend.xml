<?xml version="1.0"?>
<!-- tests/models/tc-dpend.xml — a double pendulum of two rigid links (mass,
     CoM on the link at distance a_i from its pivot, inertia about the CoM)
     chained from the world by hinges; q1 is link 1's angle from the downward
     vertical, q2 the angle of link 2 relative to link 1.  No slope. -->
<model name="tc-double-pendulum">
  <param name="g"  value="9.81"/>
  <param name="L1" value="0.7310"/>
  <param name="a1" value="0.3920"/>
  <param name="a2" value="0.2870"/>
  <param name="m1" value="1.4130"/>
  <param name="m2" value="0.8370"/>
  <param name="I1" value="0.0613"/>
  <param name="I2" value="0.0271"/>
  <world gravity="g" slope="0"/>
  <body name="link1">
    <joint name="q1" type="hinge"/>
    <inertial mass="m1" inertia="I1" com="0, -a1"/>
    <body name="link2" pos="0, -L1">
      <joint name="q2" type="hinge"/>
      <inertial mass="m2" inertia="I2" com="0, -a2"/>
    </body>
  </body>
</model>
