<?xml version="1.0" encoding="UTF-8"?>
<!-- tests/models/tk-locked.xml: models/kneed.xml with both knees latched for good
     (liftoff="hold" without release): a rigid-legged compass walker. -->
<!-- A kneed passive walker with point feet and knee lock: V. F. Hsu Chen,
     "Passive dynamic walking with knees: a point foot model", M.Eng. thesis,
     MIT (Dept. of EECS), 2007, which follows T. McGeer, "Passive walking with
     knees", Proc. IEEE Int. Conf. Robotics and Automation, 1990, 1640-1645.

     Parameters (Hsu Chen's table): hip mass mH = 0.5, thigh mass mt = 0.5,
     shank mass ms = 0.05 (all point masses); shank: a1 = 0.375 from the foot
     to the shank mass, b1 = 0.125 from the shank mass to the knee; thigh:
     a2 = 0.175 from the knee to the thigh mass, b2 = 0.325 from the thigh
     mass to the hip; shank length ls = a1 + b1, thigh length lt = a2 + b2;
     slope 0.0504 rad; g = 9.81.  (Units as in the thesis: kg, m.)

     Coordinates: xh, yh the hip (slope frame as in models/compass.xml);
     phi1, phi2 the absolute thigh angles from the slope normal (positive:
     forward, downhill); k1, k2 the knee angles (shank relative to thigh,
     positive = hyperextension, the foot moving forward).  Each knee has a
     hyperextension stop k <= 0 (a unilateral constraint like a foot).

     The step: just after heel strike both knees are locked (stops active);
     the swing knee's stop force turns tensile at once and it unlocks (three
     link phase, the stance knee stays locked by a compressive stop force);
     the swing knee straightens and strikes its stop (knee strike: a
     plastic impact through the stop, the same impact code as a heel strike,
     but not a step); the two-link phase ends with the heel strike of foot 2,
     after which the section relabels leg 2 as leg 1.

     d (default 0, the thesis) moves the foot forward in the shank frame
     (McGeer's foot offset), which makes the stance knee force compressive.
     klock (default 0) is a spring between thigh and shank of each leg with
     rest angle 1 rad: a constant torque that presses the knee into its stop.
     With the knees locked it does no work and changes nothing; with
     klock > 0 it keeps the swing knee locked, and the walker is a compass
     walker with two point masses per leg (the locked-knee limit).

     kstance (default 0) adds a lock spring on the leg-1 (stance) knee only.

     STATUS: this walker does not walk in the current engine: with these
     parameters the stance knee stop force is tensile at t = 0 (-0.0746 N m)
     and the knee-strike impulse on the stance knee is tensile, so unilateral
     stops release it; with a bilateral stop (engine gap 3, liftoff="hold",
     initial active="foot1 knee1" touching="foot2 knee2") it walks; see
     doc/models.md.

     Initial state: Hsu Chen's period-one gait, stance angle 0.1877 rad and
     swing angle -0.2884 rad from the vertical (phi1 = -phi2 = 0.2381 from the
     slope normal), stance rate -1.1014 rad/s, swing rate -0.0399 rad/s. -->
<model name="kneed-walker-knees-locked">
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
        <contact name="foot1" shape="circle" center="d, -(a1+b1)" radius="0" liftoff="fail"/>
        <stop name="knee1" joint="k1" max="0" liftoff="hold"/>
      </body>
    </body>
    <body name="thigh2">
      <joint name="phi2" type="hinge"/>
      <mass name="thighmass2" mass="mt" pos="0, -b2"/>
      <body name="shank2" pos="0, -(a2+b2)">
        <joint name="k2" type="hinge"/>
        <mass name="shankmass2" mass="ms" pos="0, -b1"/>
        <contact name="foot2" shape="circle" center="d, -(a1+b1)" radius="0" liftoff="fail"/>
        <stop name="knee2" joint="k2" max="0" liftoff="hold"/>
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

  <initial active="foot1 knee1 knee2" touching="foot2">
    <coordinate name="phi1" value="0.2381" rate="-1.1014"/>
    <coordinate name="phi2" value="-phi1"  rate="-0.0399"/>
    <coordinate name="k1" value="0"/>
    <coordinate name="k2" value="0"/>
  </initial>
</model>
