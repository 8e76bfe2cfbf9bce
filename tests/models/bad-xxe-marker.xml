<param name="XXE_MARKER_5c1e9d" value="1"/>
