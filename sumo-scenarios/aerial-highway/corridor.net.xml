<?xml version="1.0" encoding="UTF-8"?>

<!-- generated on 2026-12-12T13:32:05.275854+00:00 by Eclipse SUMO netconvert 1.28.0
<netconvertConfiguration xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance" xsi:noNamespaceSchemaLocation="http://sumo.dlr.de/xsd/netconvertConfiguration.xsd">

    <input>
        <node-files value="corridor.nod.xml"/>
        <edge-files value="corridor.edg.xml"/>
    </input>

    <output>
        <output-file value="corridor.net.xml"/>
    </output>

    <junctions>
        <no-turnarounds value="true"/>
    </junctions>

</netconvertConfiguration>
-->

<net version="1.20" junctionCornerDetail="5" limitTurnSpeed="5.50" xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance" xsi:noNamespaceSchemaLocation="http://sumo.dlr.de/xsd/net_file.xsd">

    <location netOffset="0.00,0.00" convBoundary="0.00,0.00,3000.00,0.00" origBoundary="0.00,0.00,3000.00,0.00" projParameter="!"/>

    <edge id="corridor" from="west" to="east" priority="1">
        <lane id="corridor_0" index="0" speed="20.00" length="3000.00" width="8.00" shape="0.00,-36.00 3000.00,-36.00"/>
        <lane id="corridor_1" index="1" speed="20.00" length="3000.00" width="8.00" shape="0.00,-28.00 3000.00,-28.00"/>
        <lane id="corridor_2" index="2" speed="20.00" length="3000.00" width="8.00" shape="0.00,-20.00 3000.00,-20.00"/>
        <lane id="corridor_3" index="3" speed="20.00" length="3000.00" width="8.00" shape="0.00,-12.00 3000.00,-12.00"/>
        <lane id="corridor_4" index="4" speed="20.00" length="3000.00" width="8.00" shape="0.00,-4.00 3000.00,-4.00"/>
    </edge>

    <junction id="east" type="dead_end" x="3000.00" y="0.00" incLanes="corridor_0 corridor_1 corridor_2 corridor_3 corridor_4" intLanes="" shape="3000.00,-40.00 3000.00,0.00"/>
    <junction id="west" type="dead_end" x="0.00" y="0.00" incLanes="" intLanes="" shape="0.00,0.00 0.00,-40.00"/>

</net>
