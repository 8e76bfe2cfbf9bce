<?xml version="1.0" encoding="UTF-8"?>
<!-- tests/models/hostile-names-3d.xml — the spatial rimless wheel on pins
     (tests/models/c3d-point-rimless.xml) with names that try to break out
     of the HTML <script> of `mbd-run animate`'s 3D view
     (tests/cli/animate3d.sh), as tests/models/hostile-names.xml does for
     the planar one: the model, a body, a joint, a contact and a parameter
     carry "</script><script>...</script>", "<!- -", "&", quotes and
     U+2028/U+2029.  The page must load with a silent console. -->
<model name="x&lt;/script&gt;&lt;script&gt;console.log(&quot;INJECTED&quot;);document.title=&quot;INJECTED&quot;&lt;/script&gt;&lt;!--&amp;&apos;&#x2028;&#x2029;">
  <param name="g"     value="9.81" unit="m/s^2"/>
  <param name="gamma" value="0.08" unit="rad"/>
  <param name="l"     value="1"    unit="m"/>
  <param name="n"     value="8"    unit=""/>
  <param name="M"     value="1"    unit="kg"/>
  <param name="J"     value="0.1"  unit="kg m^2"/>
  <param name="s&lt;/script&gt;&lt;script&gt;console.log(&quot;INJECTED&quot;);document.title=&quot;INJECTED&quot;&lt;/script&gt;&lt;!--" value="0.08" desc="the slope again, for --slope-param"/>
  <world gravity="g" slope="gamma" dim="3"/>
  <body name="hub&lt;/script&gt;&lt;script&gt;console.log(&quot;INJECTED&quot;);document.title=&quot;INJECTED&quot;&lt;/script&gt;&#x2028;">
    <joint name="xh" type="slide" axis="1 0 0"/>
    <joint name="yh" type="slide" axis="0 1 0"/>
    <joint name="zh" type="slide" axis="0 0 1"/>
    <joint name="phi&lt;/script&gt;&lt;script&gt;console.log(&quot;INJECTED&quot;);document.title=&quot;INJECTED&quot;&lt;/script&gt;" type="hinge" axis="1 0 0"/>
    <joint name="theta" type="hinge" axis="0 0 1"/>
    <inertial mass="M" inertia="J J J" com="0, 0, 0"/>
    <contact name="s0&lt;/script&gt;&lt;script&gt;console.log(&quot;INJECTED&quot;);document.title=&quot;INJECTED&quot;&lt;/script&gt;" shape="point" center="l*sin(0*2*pi/n), -l*cos(0*2*pi/n), 0"/>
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
  <section after="s1" independent="theta'">
    <swap a="s0&lt;/script&gt;&lt;script&gt;console.log(&quot;INJECTED&quot;);document.title=&quot;INJECTED&quot;&lt;/script&gt;" b="s1"/>
  </section>
  <initial active="s0&lt;/script&gt;&lt;script&gt;console.log(&quot;INJECTED&quot;);document.title=&quot;INJECTED&quot;&lt;/script&gt;" touching="s7">
    <coordinate name="theta" value="pi/n" rate="-1.1"/>
  </initial>
</model>
