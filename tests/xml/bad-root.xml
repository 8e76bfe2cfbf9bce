<?xml version="1.0"?>
<walker name="bad">
  <world gravity="9.81" slope="0.01"/>
</walker>
