<?xml version="1.0" encoding="UTF-8"?>
<!-- tests/test_slide.c: slide on a joint stop (no tangential row) -->
<model name="bad-slide-stop">
  <world gravity="9.81" slope="0"/>
  <body name="arm">
    <joint name="th" type="hinge"/>
    <inertial mass="1" inertia="0.01" com="0, -0.3"/>
    <stop name="lim" joint="th" min="-1" slide="coulomb"/>
  </body>
  <initial><coordinate name="th" value="0.5"/></initial>
</model>
