<?xml version="1.0" encoding="UTF-8"?>
<!-- tests/models/kneed-roundfoot.xml: models/kneed.xml with round feet
     (radius r, the circle's centre r above the point foot), written from
     doc/model-format.md for the section check of mbd_gait_map.

     The section (just after heel strike: foot1 and knee1 enforced, foot2 and
     knee2 at zero gap) holds every coordinate, and the rates phi1', phi2'
     (independent) and xh', yh', k1' (the enforced constraints), but not the
     swing knee's rate k2': the section's completion takes it from its
     <coordinate> rate, here the parameter k2rate.  The step ends with k2' = 0
     (the latch holds the knee through the heel strike), so with k2rate = 0
     the fixed point is a periodic gait, and with any other k2rate Newton still
     converges in (phi1, phi1', phi2') to a point that is not one: the
     section check names k2' and both values. -->
<model name="kneed-roundfoot">
  <param name="g"     value="9.81"   unit="m/s^2" desc="gravity"/>
  <param name="gamma" value="0.0504" unit="rad"   desc="slope angle"/>
  <param name="mH"    value="0.5"    unit="kg"    desc="hip mass"/>
  <param name="mt"    value="0.5"    unit="kg"    desc="thigh mass"/>
  <param name="ms"    value="0.05"   unit="kg"    desc="shank mass"/>
  <param name="a1"    value="0.375"  unit="m"     desc="foot to shank mass"/>
  <param name="b1"    value="0.125"  unit="m"     desc="shank mass to knee"/>
  <param name="a2"    value="0.175"  unit="m"     desc="knee to thigh mass"/>
  <param name="b2"    value="0.325"  unit="m"     desc="thigh mass to hip"/>
  <param name="d"     value="0"      unit="m"     desc="forward offset of the foot in the shank frame"/>
  <param name="klock" value="0"      unit="N m/rad" desc="knee lock spring (rest 1 rad; 0: free knees)"/>
  <param name="kstance" value="0"    unit="N m/rad" desc="extra lock spring on the leg-1 (stance) knee only"/>
  <param name="r"     value="0.1"    unit="m"     desc="foot radius"/>
  <param name="k2rate" value="0"    unit="rad/s" desc="the swing knee rate the section completes with"/>

  <world gravity="g" slope="gamma"/>

  <body name="hip">
    <joint name="xh" type="slide" axis="1 0"/>
    <joint name="yh" type="slide" axis="0 1"/>
    <mass name="hipmass" mass="mH" pos="0, 0"/>
    <body name="thigh1">
      <joint name="phi1" type="hinge"/>
      <mass name="thighmass1" mass="mt" pos="0, -b2"/>
      <body name="shank1" pos="0, -(a2+b2)">
        <joint name="k1" type="hinge"/>
        <mass name="shankmass1" mass="ms" pos="0, -b1"/>
        <contact name="foot1" shape="circle" center="d, -(a1+b1-r)" radius="r" liftoff="fail"/>
        <stop name="knee1" joint="k1" max="0" liftoff="hold" release="foot1"/>
      </body>
    </body>
    <body name="thigh2">
      <joint name="phi2" type="hinge"/>
      <mass name="thighmass2" mass="mt" pos="0, -b2"/>
      <body name="shank2" pos="0, -(a2+b2)">
        <joint name="k2" type="hinge"/>
        <mass name="shankmass2" mass="ms" pos="0, -b1"/>
        <contact name="foot2" shape="circle" center="d, -(a1+b1-r)" radius="r" liftoff="fail"/>
        <stop name="knee2" joint="k2" max="0" liftoff="hold" release="foot2"/>
      </body>
    </body>
  </body>

  <spring name="kneelock1" body1="thigh1" body2="shank1" stiffness="klock + kstance" rest="1"/>
  <spring name="kneelock2" body1="thigh2" body2="shank2" stiffness="klock" rest="1"/>

  <!-- Heel strike: past mid-stance, legs spread, swing knee locked (a foot
       that crosses the floor with the knee bent is scuffing). -->
  <guard contact="foot2" when="0 > phi1 and phi2 - phi1 > 0.05 and k2 > -1e-6"/>
  <guard contact="foot1" when="0 > phi2 and phi1 - phi2 > 0.05 and k1 > -1e-6"/>
  <fail name="fell-forward"  when="0.5*(a1+b1+a2+b2) > yh and 0 > phi1 + phi2"/>
  <fail name="fell-backward" when="0.5*(a1+b1+a2+b2) > yh and phi1 + phi2 >= 0"/>

  <section after="foot2" independent="phi1 phi1' phi2'">
    <swap a="phi1" b="phi2"/>
    <swap a="k1" b="k2"/>
    <swap a="foot1" b="foot2"/>
    <swap a="knee1" b="knee2"/>
  </section>

  <initial active="foot1 knee1" touching="foot2 knee2">
    <coordinate name="phi1" value="0.2381" rate="-1.1014"/>
    <coordinate name="phi2" value="-phi1"  rate="-0.0399"/>
    <coordinate name="k1" value="0"/>
    <coordinate name="k2" value="0" rate="k2rate"/>
  </initial>
</model>
