<?xml version="1.0"?>
<!DOCTYPE model [
  <!ENTITY secret SYSTEM "file:///tmp/mbd_test_xml_marker.txt">
]>
<model name="&secret;">
  <world gravity="9.81" slope="0.01"/>
  <param name="p" value="&secret;"/>
</model>
