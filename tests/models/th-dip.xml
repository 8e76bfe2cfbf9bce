<?xml version="1.0" encoding="UTF-8"?>
<!-- tests/models/th-dip.xml — a pendulum whose point foot passes under the
     floor for a short while: hinge at height H, foot at distance L > H, so
     the gap H - L cos(th) is negative only for |th| < acos(H/L).  Started at
     th = -0.6 with a fast swing, the foot dips below the floor and comes
     back up inside one large RK4 step (dt = 0.2 s): the gap is positive at
     both ends of the step.  With g = 0 the motion is th = -0.6 + 5.3 t
     exactly, so the first crossing is at (0.6 - acos(H/L)) / 5.3.
     armed = 0 turns every crossing into a scuff (no impact possible). -->
<model name="th-dip">
  <param name="g"     value="0"/>
  <param name="H"     value="1"/>
  <param name="L"     value="1.01"/>
  <param name="armed" value="1"/>
  <world gravity="g" slope="0"/>
  <body name="arm" pos="0, H">
    <joint name="th" type="hinge"/>
    <inertial mass="1.7" inertia="0.031" com="0, -0.6"/>
    <contact name="tip" shape="circle" center="0, -L" radius="0"/>
  </body>
  <guard contact="tip" when="armed > 0.5"/>
  <initial>
    <coordinate name="th" value="-0.6" rate="5.3"/>
  </initial>
</model>
