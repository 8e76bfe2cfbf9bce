<?xml version="1.0" encoding="UTF-8"?>
<!-- tests/test_slide.c, tests/cli/slide.sh: a block (a point foot, radius 0)
     on the slope gamma with Coulomb friction mu_f (slide="coulomb"), held by
     a spring of stiffness k along x, at rest at x = -x0 (the block starts at
     x = 0, the foothold of its initial state, x0 past the spring's rest).
     With k = 0 and mu_f < tan(gamma) it slides down at
     g (sin gamma - mu_f cos gamma); on a level floor with k > 0 and
     k x0 > mu_f m g it slides toward the spring's rest and stops after half
     a period pi sqrt(m/k), 2 (x0 - mu_f m g/k) back. -->
<model name="slide-block">
  <param name="g"     value="9.81" unit="m/s^2" desc="gravity"/>
  <param name="gamma" value="0.3"  unit="rad"   desc="slope angle"/>
  <param name="m"     value="2"    unit="kg"    desc="block mass"/>
  <param name="k"     value="0"    unit="N/m"   desc="spring stiffness along x"/>
  <param name="x0"    value="0"    unit="m"     desc="the spring's extension at the start"/>
  <param name="mu_f"  value="0.2"  unit=""      desc="friction coefficient"/>

  <world gravity="g" slope="gamma"/>

  <body name="block">
    <joint name="x" type="slide" axis="1 0"/>
    <joint name="y" type="slide" axis="0 1"/>
    <inertial mass="m" inertia="0.1"/>
    <contact name="foot" shape="circle" center="0, 0" radius="0" mu="mu_f" slide="coulomb"/>
  </body>
  <spring name="hold" joint="x" stiffness="k" rest="-x0"/>

  <initial active="foot">
    <coordinate name="x" value="0"/>
    <coordinate name="y" value="0"/>
  </initial>
</model>
