<?xml version="1.0"?>
<!DOCTYPE model SYSTEM "file:///tmp/mbd_test_xml_marker.txt">
<model name="x">
  <world gravity="9.81" slope="0.01"/>
</model>
