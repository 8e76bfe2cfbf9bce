<?xml version="1.0" encoding="UTF-8"?>
<!-- models/bicycle.xml — the Whipple-Carvallo bicycle of the benchmark of
     Meijaard, Papadopoulos, Ruina & Schwab, "Linearized dynamics equations
     for the balance and steer of a bicycle: a benchmark and review",
     Proc. R. Soc. A 463 (2007) 1955-1982.  Four rigid bodies: rear wheel R,
     rear frame with rider B, front frame (handlebar and fork) H, front
     wheel F; knife-edge wheels rolling without slip on a level floor.

     The parameters are those of the paper's Table 1 under its names and in
     its frame (x forward, y to the right, z down; the reference
     configuration upright with zero steer, the rear contact at the origin).
     This model's frame is the slope frame: x forward, y up, z = x × y to
     the right, so a point (x, y, z) of the paper is (x, −z, y) here, and an
     inertia tensor's entries map as Ixx → Ixx, Izz → Iyy, Iyy → Izz,
     Ixz → −Ixy (the inertial elements below do it from the paper's values).

     Coordinates: the rear hub's position (x, y, z; y is solved from the
     rear contact), the rear frame's yaw (about the downward vertical, the
     paper's ψ), roll (about its forward axis, the paper's φ, positive
     leaning right) and pitch (about its lateral axis, solved from the front
     contact), the steer angle (about the steer axis pointing down, the
     paper's δ, positive steering right), and the wheels' rotation angles
     (thr, thf).  The forward speed is the parameter v: <initial> is the
     upright straight motion at speed v (thr' = −v/rR, thf' = −v/rF), with
     the roll rate droll as a perturbation for simulations.

     mbd-run linearize models/bicycle.xml coords roll,steer gives the
     eigenvalues of the paper's linearized equations (its Table 2);
     with param v from 0 to 10 the weave and capsize speeds. -->
<model name="whipple-bicycle">
  <param name="w" value="1.02" unit="m" desc="wheel base"/>
  <param name="c" value="0.08" unit="m" desc="trail"/>
  <param name="lambda" value="pi/10" unit="rad" desc="steer axis tilt"/>
  <param name="g" value="9.81" unit="m/s^2" desc="gravity"/>
  <param name="v" value="4.6" unit="m/s" desc="forward speed"/>
  <param name="rR" value="0.3" unit="m" desc="rear wheel radius"/>
  <param name="mR" value="2" unit="kg" desc="rear wheel mass"/>
  <param name="IRxx" value="0.0603" unit="kg m^2" desc="rear wheel moment about a diameter"/>
  <param name="IRyy" value="0.12" unit="kg m^2" desc="rear wheel moment about its axle"/>
  <param name="xB" value="0.3" unit="m" desc="rear body centre of mass, forward"/>
  <param name="zB" value="-0.9" unit="m" desc="rear body centre of mass, down"/>
  <param name="mB" value="85" unit="kg" desc="rear body mass"/>
  <param name="IBxx" value="9.2" unit="kg m^2"/>
  <param name="IByy" value="11" unit="kg m^2"/>
  <param name="IBzz" value="2.8" unit="kg m^2"/>
  <param name="IBxz" value="2.4" unit="kg m^2"/>
  <param name="xH" value="0.9" unit="m" desc="front frame centre of mass, forward"/>
  <param name="zH" value="-0.7" unit="m" desc="front frame centre of mass, down"/>
  <param name="mH" value="4" unit="kg" desc="front frame mass"/>
  <param name="IHxx" value="0.05892" unit="kg m^2"/>
  <param name="IHyy" value="0.06" unit="kg m^2"/>
  <param name="IHzz" value="0.00708" unit="kg m^2"/>
  <param name="IHxz" value="-0.00756" unit="kg m^2"/>
  <param name="rF" value="0.35" unit="m" desc="front wheel radius"/>
  <param name="mF" value="3" unit="kg" desc="front wheel mass"/>
  <param name="IFxx" value="0.1405" unit="kg m^2" desc="front wheel moment about a diameter"/>
  <param name="IFyy" value="0.28" unit="kg m^2" desc="front wheel moment about its axle"/>
  <param name="droll" value="0" unit="rad/s" desc="initial roll rate (a perturbation)"/>
  <world gravity="g" slope="0" dim="3"/>
  <body name="rearframe">
    <joint name="x" type="slide" axis="1, 0, 0"/>
    <joint name="y" type="slide" axis="0, 1, 0"/>
    <joint name="z" type="slide" axis="0, 0, 1"/>
    <joint name="yaw" type="hinge" axis="0, -1, 0"/>
    <joint name="roll" type="hinge" axis="1, 0, 0"/>
    <joint name="pitch" type="hinge" axis="0, 0, 1"/>
    <inertial mass="mB" com="xB, -zB - rR, 0" inertia="IBxx, IBzz, IByy, -IBxz, 0, 0"/>
    <body name="rearwheel">
      <joint name="thr" type="hinge" axis="0, 0, 1"/>
      <inertial mass="mR" inertia="IRxx, IRxx, IRyy"/>
      <contact name="rear" shape="disc" center="0, 0, 0" axis="0, 0, 1" radius="rR"/>
    </body>
    <body name="frontframe" pos="w + c, -rR, 0">
      <joint name="steer" type="hinge" axis="sin(lambda), -cos(lambda), 0"/>
      <inertial mass="mH" com="xH - w - c, -zH, 0" inertia="IHxx, IHzz, IHyy, -IHxz, 0, 0"/>
      <body name="frontwheel" pos="-c, rF, 0">
        <joint name="thf" type="hinge" axis="0, 0, 1"/>
        <inertial mass="mF" inertia="IFxx, IFxx, IFyy"/>
        <contact name="front" shape="disc" center="0, 0, 0" axis="0, 0, 1" radius="rF"/>
      </body>
    </body>
  </body>
  <fail name="fell" when="abs(roll) > 1.2"/>
  <initial active="rear front">
    <coordinate name="roll" rate="droll"/>
    <coordinate name="steer" rate="0"/>
    <coordinate name="thr" rate="-v/rR"/>
  </initial>
</model>
