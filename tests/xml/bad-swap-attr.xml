<?xml version="1.0"?>
<model name="bad">
  <param name="l" value="0.4"/>
  <world gravity="9.81" slope="0.01"/>
  <section after="c" independent="q">
    <swap a="q"/>
  </section>
</model>
