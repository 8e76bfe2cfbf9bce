<?xml version="1.0" encoding="UTF-8"?>
<!-- tests/test_contact3d.c: c3d-disc.xml with the disc's axis along the
     body y axis, which is the floor normal at the initial state (no lean,
     no heading): the disc has no contact point there, and the load is
     refused with the contact's file:line. -->
<model name="c3d-disc-flat">
  <param name="g" value="9.81" unit="m/s^2"/>
  <param name="gamma" value="0.0731" unit="rad"/>
  <param name="m" value="1.37" unit="kg"/>
  <param name="R" value="0.213" unit="m"/>
  <param name="rho" value="0" unit="m" desc="tube radius (0: knife edge)"/>
  <param name="A" value="0.25*m*R^2" unit="kg m^2" desc="about a diameter"/>
  <param name="C" value="0.5*m*R^2" unit="kg m^2" desc="about the axis"/>
  <param name="phi0" value="0" unit="rad" desc="initial lean"/>
  <param name="psid0" value="0" unit="rad/s" desc="initial heading rate"/>
  <param name="v0" value="0" unit="m/s" desc="initial speed of the centre along the heading"/>
  <world gravity="g" slope="gamma" dim="3"/>
  <body name="wheel">
    <joint name="x" type="slide" axis="1 0 0"/>
    <joint name="y" type="slide" axis="0 1 0"/>
    <joint name="z" type="slide" axis="0 0 1"/>
    <joint name="psi" type="hinge" axis="0 1 0"/>
    <joint name="phi" type="hinge" axis="1 0 0"/>
    <joint name="th" type="hinge" axis="0 0 1"/>
    <inertial mass="m" inertia="A A C" com="0 0 0"/>
    <contact name="rim" shape="disc" center="0 0 0" axis="0 1 0" radius="R" tube="rho"/>
  </body>
  <initial active="rim">
    <coordinate name="phi" value="phi0"/>
    <coordinate name="psi" rate="psid0"/>
    <coordinate name="x" rate="v0"/>
  </initial>
</model>
