<?xml version="1.0" encoding="UTF-8"?>

<!-- generated on 2026-12-15T21:11:21.934296+00:00 by Eclipse SUMO netconvert 1.28.0
<netconvertConfiguration xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance" xsi:noNamespaceSchemaLocation="http://sumo.dlr.de/xsd/netconvertConfiguration.xsd">

    <input>
        <node-files value="bent.nod.xml"/>
        <edge-files value="bent.edg.xml"/>
    </input>

    <output>
        <output-file value="bent.net.xml"/>
    </output>

    <report>
        <no-warnings value="true"/>
    </report>

</netconvertConfiguration>
-->

<net version="1.20" junctionCornerDetail="5" limitTurnSpeed="5.50" xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance" xsi:noNamespaceSchemaLocation="http://sumo.dlr.de/xsd/net_file.xsd">

    <location netOffset="0.00,0.00" convBoundary="0.00,0.00,1273.00,2773.00" origBoundary="0.00,0.00,1273.00,2773.00" projParameter="!"/>

    <edge id=":m_0" function="internal">
        <lane id=":m_0_0" index="0" speed="8.41" length="6.31" shape="8.00,1497.57 8.66,1498.51 10.15,1499.66 11.79,1500.75 12.84,1501.53"/>
        <lane id=":m_0_1" index="1" speed="9.69" length="8.53" shape="4.80,1497.57 5.60,1498.86 7.42,1500.79 9.38,1502.66 10.58,1503.79"/>
        <lane id=":m_0_2" index="2" speed="11.14" length="11.40" shape="1.60,1497.57 2.11,1500.64 3.52,1502.40 5.65,1503.87 8.31,1506.05"/>
    </edge>

    <edge id="north" from="s" to="m" priority="-1">
        <lane id="north_0" index="0" speed="20.00" length="1497.57" shape="11.20,0.00 11.20,1497.57"/>
        <lane id="north_1" index="1" speed="20.00" length="1497.57" shape="8.00,0.00 8.00,1497.57"/>
        <lane id="north_2" index="2" speed="20.00" length="1497.57" shape="4.80,0.00 4.80,1497.57"/>
        <lane id="north_3" index="3" speed="20.00" length="1497.57" shape="1.60,0.00 1.60,1497.57"/>
    </edge>
    <edge id="northeast" from="m" to="e" priority="-1">
        <lane id="northeast_0" index="0" speed="20.00" length="1790.14" shape="12.84,1501.53 1278.66,2767.34"/>
        <lane id="northeast_1" index="1" speed="20.00" length="1790.14" shape="10.58,1503.79 1276.39,2769.61"/>
        <lane id="northeast_2" index="2" speed="20.00" length="1790.14" shape="8.31,1506.05 1274.13,2771.87"/>
    </edge>

    <junction id="e" type="dead_end" x="1273.00" y="2773.00" incLanes="northeast_0 northeast_1 northeast_2" intLanes="" shape="1279.79,2766.21 1273.00,2773.00"/>
    <junction id="m" type="priority" x="0.00" y="1500.00" incLanes="north_0 north_1 north_2 north_3" intLanes=":m_0_0 :m_0_1 :m_0_2" shape="7.18,1507.18 13.97,1500.40 13.32,1499.56 13.09,1499.10 12.93,1498.62 12.83,1498.11 12.80,1497.57 0.00,1497.57 0.24,1500.07 0.92,1501.78 2.00,1503.03 3.43,1504.14 5.18,1505.41">
        <request index="0" response="000" foes="000" cont="0"/>
        <request index="1" response="000" foes="000" cont="0"/>
        <request index="2" response="000" foes="000" cont="0"/>
    </junction>
    <junction id="s" type="dead_end" x="0.00" y="0.00" incLanes="" intLanes="" shape="0.00,0.00 12.80,0.00"/>

    <connection from="north" to="northeast" fromLane="1" toLane="0" via=":m_0_0" dir="r" state="M"/>
    <connection from="north" to="northeast" fromLane="2" toLane="1" via=":m_0_1" dir="r" state="M"/>
    <connection from="north" to="northeast" fromLane="3" toLane="2" via=":m_0_2" dir="r" state="M"/>

    <connection from=":m_0" to="northeast" fromLane="0" toLane="0" dir="r" state="M"/>
    <connection from=":m_0" to="northeast" fromLane="1" toLane="1" dir="r" state="M"/>
    <connection from=":m_0" to="northeast" fromLane="2" toLane="2" dir="r" state="M"/>

</net>
