<?xml version="1.0" encoding="UTF-8"?>
<!-- A walker that steers by leaning: models/compass3d.xml (the paper's
     round-foot walker in space, hip width 2b, toroidal feet) with an ankle
     between each leg and its foot, a hinge whose axis lies in the leg's
     sagittal plane, tilted by alpha from the leg's forward axis towards the
     leg (up).  This is the lean-to-yaw coupling of Wisse & Schwab's
     skateboard ankle (Proc. CLAWAR 2001; IJRR 2005): a turn a about the
     axis is a roll a cos(alpha) of the foot against the leg and a yaw
     a sin(alpha), so a leg that leans on its foot turns the foot's rolling
     direction, and the walker steers.  alpha = 0 is a pure roll ankle.
     The ankle is at the centre of the foot's sagittal circle, with a
     torsion spring-damper (k, cd; rest 0; cd near the swing foot's critical
     damping 2 sqrt(k If): a lightly damped swing foot rings at ~100 Hz and
     makes the step map rough, doc/models.md).  The foot has a small mass mf:
     the mass matrix of the swing leg must be regular, and a massless foot
     between the ankle and nothing else is a free, massless degree of
     freedom.  With RK4 at dt = 1e-3 keep cd/If below ~2800 1/s (the
     damped mode's decay rate against RK4's stability limit).  The section is compass3d's, mirrored, with both ankle angles
     (about an axis in the x-y plane, so the mirror z -> -z negates them)
     and their rates: 11 independent variables.  With the ankles locked and
     mf = 0 it is compass3d.xml (tests/test_leansteer). -->
<model name="leansteer-3d">
  <param name="g"     value="9.81" unit="m/s^2" desc="gravity"/>
  <param name="gamma" value="0.01" unit="rad"   desc="slope angle"/>
  <param name="l"     value="0.4"  unit="m"     desc="leg length (hip to the bottom of the foot)"/>
  <param name="r"     value="0.1"  unit="m"     desc="foot radius in the sagittal plane"/>
  <param name="rho"   value="0.05" unit="m"     desc="foot radius across the foot (lateral), at most r"/>
  <param name="b"     value="0.02" unit="m"     desc="half the hip width (each leg b from the axle's centre)"/>
  <param name="c"     value="0.1"  unit="m"     desc="leg CoM below the hip, along the leg"/>
  <param name="m"     value="1"    unit="kg"    desc="leg mass"/>
  <param name="I"     value="0.01" unit="kg m^2" desc="leg moment of inertia about its CoM, about the axle (the paper's I)"/>
  <param name="Ix"    value="0.0103" unit="kg m^2" desc="leg moment about its forward axis"/>
  <param name="Iy"    value="0.0007" unit="kg m^2" desc="leg moment about its own long axis"/>
  <param name="alpha" value="0.5"    unit="rad"   desc="ankle axis tilt from the leg's forward axis towards the leg"/>
  <param name="mf"    value="0.05" unit="kg"    desc="foot mass (at the ankle, the foot circle's centre)"/>
  <param name="If"    value="1e-4" unit="kg m^2" desc="foot moment of inertia (each principal axis)"/>
  <param name="k"     value="20"    unit="N m/rad" desc="ankle torsion spring stiffness"/>
  <param name="cd"    value="0.15"    unit="N m s/rad" desc="ankle damping"/>

  <world gravity="g" slope="gamma" dim="3"/>

  <body name="axle">
    <joint name="xh"   type="slide" axis="1 0 0"/>
    <joint name="yh"   type="slide" axis="0 1 0"/>
    <joint name="zh"   type="slide" axis="0 0 1"/>
    <joint name="yaw"  type="hinge" axis="0 1 0"/>
    <joint name="roll" type="hinge" axis="1 0 0"/>
    <body name="leg1" pos="0, 0, b">
      <joint name="phi1" type="hinge" axis="0 0 1"/>
      <inertial mass="m" inertia="Ix Iy I" com="0, -c, 0"/>
      <body name="foot1" pos="0, -(l-r), 0">
        <joint name="a1" type="hinge" axis="cos(alpha), sin(alpha), 0"/>
        <inertial mass="mf" inertia="If If If"/>
        <contact name="sole1" shape="disc" center="0, 0, 0" axis="0 0 1" radius="r - rho" tube="rho"
                 liftoff="fail"/>
      </body>
    </body>
    <body name="leg2" pos="0, 0, -b">
      <joint name="phi2" type="hinge" axis="0 0 1"/>
      <inertial mass="m" inertia="Ix Iy I" com="0, -c, 0"/>
      <body name="foot2" pos="0, -(l-r), 0">
        <joint name="a2" type="hinge" axis="cos(alpha), sin(alpha), 0"/>
        <inertial mass="mf" inertia="If If If"/>
        <contact name="sole2" shape="disc" center="0, 0, 0" axis="0 0 1" radius="r - rho" tube="rho"
                 liftoff="fail"/>
      </body>
    </body>
  </body>
  <spring name="ankle1" joint="a1" stiffness="k" damping="cd"/>
  <spring name="ankle2" joint="a2" stiffness="k" damping="cd"/>

  <!-- the paper's heel-strike test, as in models/compass3d.xml -->
  <guard contact="sole2" when="0 > phi1 and phi2 - phi1 > 0.05"/>
  <guard contact="sole1" when="0 > phi2 and phi1 - phi2 > 0.05"/>
  <fail name="fell-forward"  when="0.5*l > yh and 0 > phi1 + phi2"/>
  <fail name="fell-backward" when="0.5*l > yh and phi1 + phi2 >= 0"/>

  <!-- after heel strike of foot 2, relabelled so that leg 1 stands again: the
       legs and ankles swap and the world is mirrored z -> -z, which negates
       the lateral position, yaw, roll and the ankle angles (about axes in
       the x-y plane) with their rates -->
  <section after="sole2" independent="phi1 yaw roll a1 a2 phi1' phi2' yaw' roll' a1' a2'"
           guess="0.1918, -0.3595, 0.005965, -4.132e-05, -0.004806, -1.282, -1.097, -0.1456, -0.09158, 1.036, 0.2263"
           negate="zh yaw roll a1 a2">
    <swap a="phi1" b="phi2"/>
    <swap a="a1" b="a2"/>
    <swap a="sole1" b="sole2"/>
  </section>

  <!-- the gait at the defaults (rounded; `mbd-run fixedpoint` starts here) -->
  <initial active="sole1" touching="sole2">
    <coordinate name="phi1" value="0.1917537037" rate="-1.2818586220"/>
    <coordinate name="phi2" value="-phi1"  rate="-1.0970182970"/>
    <coordinate name="yaw"  value="-0.3595056068" rate="-0.1456115622"/>
    <coordinate name="roll" value="0.0059647193" rate="-0.0915763466"/>
    <coordinate name="a1"   value="-0.0000413194" rate="1.0364669680"/>
    <coordinate name="a2"   value="-0.0048061545" rate="0.2263062187"/>
  </initial>
</model>
