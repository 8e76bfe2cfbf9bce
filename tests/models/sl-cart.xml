<?xml version="1.0" encoding="UTF-8"?>
<!-- tests/test_slide.c: a cart (a point foot) with a pendulum on a level
     floor, frictionless with mu_f = 0 (slide="coulomb"): the floor pushes
     along y alone, so the horizontal momentum
     (M + m) x' + m L cos(phi) phi' is conserved while the cart slides back
     and forth. -->
<model name="slide-cart">
  <param name="g"    value="9.81" unit="m/s^2" desc="gravity"/>
  <param name="M"    value="1"    unit="kg"    desc="cart mass"/>
  <param name="mp"   value="0.5"  unit="kg"    desc="pendulum bob mass"/>
  <param name="L"    value="0.3"  unit="m"     desc="pendulum length"/>
  <param name="mu_f" value="0"    unit=""      desc="friction coefficient"/>
  <world gravity="g" slope="0"/>
  <body name="cart">
    <joint name="x" type="slide" axis="1 0"/>
    <joint name="y" type="slide" axis="0 1"/>
    <inertial mass="M" inertia="0.01"/>
    <contact name="foot" shape="circle" center="0, 0" radius="0" mu="mu_f" slide="coulomb"/>
    <body name="pend">
      <joint name="phi" type="hinge"/>
      <inertial mass="mp" inertia="0" com="0, -L"/>
    </body>
  </body>
  <initial active="foot">
    <coordinate name="phi" value="0.6"/>
  </initial>
</model>
