<?xml version="1.0"?>
<!DOCTYPE model [
  <!ENTITY leak SYSTEM "bad-xxe-marker.xml">
]>
<!-- tests/models/bad-xxe.xml: an external (SYSTEM) entity pointing at a file
     with a marker (bad-xxe-marker.xml); the marker must never appear in any
     output, the DOCTYPE on line 2 is refused (tests/cli/bad_input.sh). -->
<model name="xxe">
  &leak;
  <param name="g" value="9.81"/>
  <world gravity="g" slope="0"/>
  <body name="b">
    <joint name="q" type="hinge"/>
    <inertial mass="1" inertia="0.1" com="0, -1"/>
  </body>
</model>
