<?xml version="1.0"?>
<model name="bad">
  <param name="l" value="0.4"/>
</model>
