<?xml version="1.0" encoding="UTF-8"?>
<!-- The compass-gait biped of A. Goswami, B. Thuilot and B. Espiau,
     "Compass-like biped robot. Part I: Stability and bifurcation of passive
     gaits", INRIA Research Report RR-2996, 1996, and "A study of the passive
     gait of a compass-like biped robot: symmetry and chaos", Int. J. Robotics
     Research 17(12):1282-1301, 1998.

     Two rigid legs of length l = a + b with point feet, each with its mass m
     concentrated at distance a from the foot (b from the hip), and a point
     mass m_H at the hip; slope 3 degrees.  Each leg is a body with a point
     mass at (0, -b) (no rotational inertia of its own: the point mass gives
     the hinge the inertia m b^2, so the mass matrix is positive definite);
     the feet are circles of radius 0.

     Coordinates as in models/compass.xml (slope frame, absolute leg angles
     phi from the slope normal, positive: foot downhill).  The paper measures
     the leg angles from the vertical: theta = phi - gamma.

     Initial state: the paper's period-one gait at 3 degrees, theta_s = 0.2187,
     theta_ns = -0.3234 (so phi1 = -phi2 = 0.2711 in the slope frame), stance
     rate -1.0918 rad/s, swing rate -0.3772 rad/s just after heel strike. -->
<model name="goswami-compass">
  <param name="g"     value="9.81"       unit="m/s^2" desc="gravity"/>
  <param name="gamma" value="3*pi/180"   unit="rad"   desc="slope angle (3 degrees)"/>
  <param name="a"     value="0.5"        unit="m"     desc="foot to leg mass"/>
  <param name="b"     value="0.5"        unit="m"     desc="leg mass to hip"/>
  <param name="m"     value="5"          unit="kg"    desc="leg mass"/>
  <param name="mH"    value="10"         unit="kg"    desc="hip mass"/>

  <world gravity="g" slope="gamma"/>

  <body name="hip">
    <joint name="xh" type="slide" axis="1 0"/>
    <joint name="yh" type="slide" axis="0 1"/>
    <mass name="hipmass" mass="mH" pos="0, 0"/>
    <body name="leg1">
      <joint name="phi1" type="hinge"/>
      <mass name="legmass1" mass="m" pos="0, -b"/>
      <contact name="foot1" shape="circle" center="0, -(a+b)" radius="0" liftoff="fail"/>
    </body>
    <body name="leg2">
      <joint name="phi2" type="hinge"/>
      <mass name="legmass2" mass="m" pos="0, -b"/>
      <contact name="foot2" shape="circle" center="0, -(a+b)" radius="0" liftoff="fail"/>
    </body>
  </body>

  <guard contact="foot2" when="0 > phi1 and phi2 - phi1 > 0.05"/>
  <guard contact="foot1" when="0 > phi2 and phi1 - phi2 > 0.05"/>
  <fail name="fell-forward"  when="0.5*(a+b) > yh and 0 > phi1 + phi2"/>
  <fail name="fell-backward" when="0.5*(a+b) > yh and phi1 + phi2 >= 0"/>

  <section after="foot2" independent="phi1 phi1' phi2'">
    <swap a="phi1" b="phi2"/>
    <swap a="foot1" b="foot2"/>
  </section>

  <initial active="foot1" touching="foot2">
    <coordinate name="phi1" value="0.2711" rate="-1.0918"/>
    <coordinate name="phi2" value="-phi1"  rate="-0.3772"/>
  </initial>
</model>
