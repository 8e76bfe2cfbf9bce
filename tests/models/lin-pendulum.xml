<?xml version="1.0"?>
<!-- tests/models/lin-pendulum.xml — one rigid link on a hinge at the world
     origin (no slope), its CoM at distance c below the hinge at theta = 0,
     with a rotational spring-damper to the world (stiffness k, damping b,
     rest angle rest).  About theta = theta0 with rest = theta0 the linearised
     motion is J x'' + b x' + (k + m g c cos theta0) x = 0, J = I + m c^2:
     hanging (theta0 = 0, k = b = 0) eigenvalues +-i w, w^2 = m g c / J;
     inverted (theta0 = pi) real +-sqrt((m g c - k) / J), which turn
     imaginary at k = m g c; a complex pair crosses the imaginary axis at
     b = 0 (Hopf).  For tests/test_linear.c and tests/cli/linearize.sh. -->
<model name="lin-pendulum">
  <param name="g"    value="9.81"/>
  <param name="m"    value="1.385"/>
  <param name="c"    value="0.2735"/>
  <param name="I"    value="0.04137"/>
  <param name="k"    value="0"/>
  <param name="b"    value="0"/>
  <param name="rest" value="0"/>
  <world gravity="g" slope="0"/>
  <body name="link">
    <joint name="theta" type="hinge"/>
    <inertial mass="m" inertia="I" com="0, -c"/>
  </body>
  <spring name="base" body2="link" stiffness="k" damping="b" rest="rest"/>
  <initial>
    <coordinate name="theta" value="0" rate="0"/>
  </initial>
</model>
