<?xml version="1.0" encoding="UTF-8"?>
<!-- tests/test_slide.c, tests/cli/slide.sh, doc/tutorial.md: the compass
     walker of tests/models/fr-compass.xml with sliding feet
     (slide="coulomb" beside mu="mu_f"): with mu_f = 0.14, just under the
     stance need 0.1451, the stance foot slides and sticks again; the heel
     strike needs 0.1664, so below that a step still ends in slip.
     The compass walker with round feet of Wisse & Schwab, "First steps in
     passive dynamic walking" (2005): Table 1's parameters, Table 2's initial
     state (which is the walker's fixed point).  Coordinates: x along the
     slope (downhill positive), y normal to it, angles counter-clockwise from
     the slope normal; the hip carries two slide joints (x_h, y_h) and each leg
     a hinge (its absolute angle phi). -->
<model name="compass-sliding">
  <param name="g"     value="9.81" unit="m/s^2" desc="gravity"/>
  <param name="gamma" value="0.01" unit="rad"   desc="slope angle"/>
  <param name="l"     value="0.4"  unit="m"     desc="leg length"/>
  <param name="r"     value="0.1"  unit="m"     desc="foot radius"/>
  <param name="c"     value="0.1"  unit="m"     desc="CoM below the hip, along the leg"/>
  <param name="w"     value="0"    unit="m"     desc="CoM offset, perpendicular to the leg"/>
  <param name="m"     value="1"    unit="kg"    desc="leg mass"/>
  <param name="I"     value="0.01" unit="kg m^2" desc="leg moment of inertia about its CoM"/>
  <param name="mu_f"  value="0.5"  unit=""      desc="friction coefficient of the feet"/>

  <world gravity="g" slope="gamma"/>

  <body name="hip">
    <joint name="xh" type="slide" axis="1 0"/>
    <joint name="yh" type="slide" axis="0 1"/>
    <body name="leg1">
      <joint name="phi1" type="hinge"/>
      <inertial mass="m" inertia="I" com="w, -c"/>
      <contact name="foot1" shape="circle" center="0, -(l-r)" radius="r" liftoff="fail" mu="mu_f" slide="coulomb"/>
    </body>
    <body name="leg2">
      <joint name="phi2" type="hinge"/>
      <inertial mass="m" inertia="I" com="w, -c"/>
      <contact name="foot2" shape="circle" center="0, -(l-r)" radius="r" liftoff="fail" mu="mu_f" slide="coulomb"/>
    </body>
  </body>

  <!-- The paper's four-level heel-strike test: the gap changed sign downward
       (the event itself), the stance leg has passed mid-stance, and the legs
       are spread (not the scuffing of a swing foot at mid-stance). -->
  <guard contact="foot2" when="0 > phi1 and phi2 - phi1 > 0.05"/>
  <guard contact="foot1" when="0 > phi2 and phi1 - phi2 > 0.05"/>
  <!-- Falls: the hip comes down to half the leg length. -->
  <fail name="fell-forward"  when="0.5*l > yh and 0 > phi1 + phi2"/>
  <fail name="fell-backward" when="0.5*l > yh and phi1 + phi2 >= 0"/>

  <!-- Poincare section just after heel strike of foot2, mirrored so that
       leg 1 is the stance leg again.  The guess is the paper's starting point
       for Newton-Raphson (Section 3). -->
  <section after="foot2" independent="phi1 phi1' phi2'" guess="0.15, -1, -1">
    <swap a="phi1" b="phi2"/>
    <swap a="foot1" b="foot2"/>
  </section>

  <!-- Table 2: leg 1 stands, leg 2 has just struck (both feet on the floor). -->
  <initial active="foot1" touching="foot2">
    <coordinate name="phi1" value="0.2015" rate="-1.4052"/>
    <coordinate name="phi2" value="-phi1"  rate="-1.1205"/>
  </initial>
</model>
