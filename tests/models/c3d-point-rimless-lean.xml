<?xml version="1.0" encoding="UTF-8"?>
<!-- tests/models/c3d-point-rimless.xml with the lean in its section
     (tests/cli/spatial_cmds.sh): independent phi, phi' and theta', so that
     the step map has the lateral multipliers and a basin can be sliced
     over a lateral and a sagittal variable.  The rest as there:
     A spatial rimless wheel on point feet (tests/test_pointfoot.c): the
     hub of models/rimless.xml free in space (slides xh, yh, zh, a lean
     hinge phi about x, the wheel's hinge theta about z), a moment of
     inertia J about every axis, and 8 spokes ending in point feet (pins:
     two anchors each).  The section is the one of models/rimless.xml, just
     after the impact of s1 with the swap s0/s1 (both pins: two anchors
     each), theta' independent; upright (phi = 0) the wheel rolls in its
     plane. -->
<model name="c3d-point-rimless-lean">
  <param name="g"     value="9.81" unit="m/s^2"/>
  <param name="gamma" value="0.08" unit="rad"/>
  <param name="l"     value="1"    unit="m"/>
  <param name="n"     value="8"    unit=""/>
  <param name="M"     value="1"    unit="kg"/>
  <param name="J"     value="0.1"  unit="kg m^2"/>
  <world gravity="g" slope="gamma" dim="3"/>
  <body name="hub">
    <joint name="xh" type="slide" axis="1 0 0"/>
    <joint name="yh" type="slide" axis="0 1 0"/>
    <joint name="zh" type="slide" axis="0 0 1"/>
    <joint name="phi" type="hinge" axis="1 0 0"/>
    <joint name="theta" type="hinge" axis="0 0 1"/>
    <inertial mass="M" inertia="J J J" com="0, 0, 0"/>
    <contact name="s0" shape="point" center="l*sin(0*2*pi/n), -l*cos(0*2*pi/n), 0"/>
    <contact name="s1" shape="point" center="l*sin(1*2*pi/n), -l*cos(1*2*pi/n), 0"/>
    <contact name="s2" shape="point" center="l*sin(2*2*pi/n), -l*cos(2*2*pi/n), 0"/>
    <contact name="s3" shape="point" center="l*sin(3*2*pi/n), -l*cos(3*2*pi/n), 0"/>
    <contact name="s4" shape="point" center="l*sin(4*2*pi/n), -l*cos(4*2*pi/n), 0"/>
    <contact name="s5" shape="point" center="l*sin(5*2*pi/n), -l*cos(5*2*pi/n), 0"/>
    <contact name="s6" shape="point" center="l*sin(6*2*pi/n), -l*cos(6*2*pi/n), 0"/>
    <contact name="s7" shape="point" center="l*sin(7*2*pi/n), -l*cos(7*2*pi/n), 0"/>
  </body>
  <fail name="rolled-back" when="theta > 3*pi/n"/>
  <fail name="fell"        when="0.5*l*cos(pi/n) > yh"/>
  <section after="s1" independent="phi phi' theta'">
    <swap a="s0" b="s1"/>
  </section>
  <initial active="s0" touching="s7">
    <coordinate name="theta" value="pi/n" rate="-1.1"/>
  </initial>
</model>
