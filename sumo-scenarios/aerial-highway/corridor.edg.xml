<?xml version="1.0" encoding="UTF-8"?>
<!-- One 3 km edge with 5 aerial lanes. Lane index 0 is the rightmost lane in SUMO;
     scenario.toml maps each lane index to an altitude. -->
<edges xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance" xsi:noNamespaceSchemaLocation="http://sumo.dlr.de/xsd/edges_file.xsd">
    <edge id="corridor" from="west" to="east" numLanes="5" speed="20.0" width="8.0" priority="1"/>
</edges>
