<?xml version="1.0"?>
<model name="bad">
  <param name="l" value="0.4"/>
  <world gravity="9.81" slope="0.01"/>
  <body name="hip">
    <contact name="foot" shape="circle" center="0 0" radius="0" liftoff="hold"/>
  </body>
</model>
