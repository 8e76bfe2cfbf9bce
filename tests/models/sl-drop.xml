<?xml version="1.0" encoding="UTF-8"?>
<!-- tests/test_slide.c, tests/cli/slide.sh: a block (a point foot) dropped
     from the height y0 with the speed vx0 along a level floor, Coulomb
     friction mu_f (slide="coulomb").  It lands at vy = -sqrt(2 g y0); the
     sticking impulses need vx0/|vy|: above mu_f it slides through the
     impact, leaving it at vx0 - mu_f |vy|, then slides on, decelerated by
     mu_f g, and sticks after (vx0 - mu_f |vy|)/(mu_f g). -->
<model name="slide-drop">
  <param name="g"    value="9.81" unit="m/s^2" desc="gravity"/>
  <param name="m"    value="2"    unit="kg"    desc="block mass"/>
  <param name="y0"   value="0.05" unit="m"     desc="drop height"/>
  <param name="vx0"  value="1"    unit="m/s"   desc="speed along the floor"/>
  <param name="mu_f" value="0.3"  unit=""      desc="friction coefficient"/>

  <world gravity="g" slope="0"/>

  <body name="block">
    <joint name="x" type="slide" axis="1 0"/>
    <joint name="y" type="slide" axis="0 1"/>
    <inertial mass="m" inertia="0.1"/>
    <contact name="foot" shape="circle" center="0, 0" radius="0" mu="mu_f" slide="coulomb"/>
  </body>

  <initial>
    <coordinate name="x" value="0" rate="vx0"/>
    <coordinate name="y" value="y0" rate="0"/>
  </initial>
</model>
