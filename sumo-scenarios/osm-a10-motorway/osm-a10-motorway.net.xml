<?xml version="1.0" encoding="UTF-8"?>

<!-- generated on 2026-12-18T10:40:25.504518+00:00 by Eclipse SUMO netconvert 1.28.0
<netconvertConfiguration xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance" xsi:noNamespaceSchemaLocation="http://sumo.dlr.de/xsd/netconvertConfiguration.xsd">

    <input>
        <sumo-net-file value="osm.net.xml"/>
    </input>

    <output>
        <output-file value="osm-a10-motorway.net.xml"/>
        <output.street-names value="true"/>
    </output>

    <processing>
        <geometry.min-radius.fix.railways value="false"/>
        <geometry.avoid-overlap value="false"/>
        <geometry.max-grade.fix value="false"/>
        <offset.disable-normalization value="true"/>
    </processing>

    <edge_removal>
        <keep-edges.by-type value="highway.motorway,highway.motorway_link"/>
        <remove-edges.isolated value="true"/>
    </edge_removal>

    <junctions>
        <no-turnarounds value="true"/>
        <junctions.limit-turn-speed value="-1.00"/>
    </junctions>

    <report>
        <no-warnings value="true"/>
    </report>

</netconvertConfiguration>
-->

<net version="1.20" junctionCornerDetail="5" avoidOverlap="0" xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance" xsi:noNamespaceSchemaLocation="http://sumo.dlr.de/xsd/net_file.xsd">

    <location netOffset="-402990.32,-5794389.48" convBoundary="330.80,2104.44,2817.12,3173.89" origBoundary="13.576712,52.291597,13.630952,52.319872" projParameter="+proj=utm +zone=33 +ellps=WGS84 +datum=WGS84 +units=m +no_defs"/>

    <type id="highway.motorway" priority="13" numLanes="2" speed="44.44" allow="private emergency authority army vip passenger hov taxi bus coach delivery truck trailer motorcycle evehicle custom1 custom2" oneway="1"/>
    <type id="highway.motorway_link" priority="12" numLanes="1" speed="22.22" allow="private emergency authority army vip passenger hov taxi bus coach delivery truck trailer motorcycle evehicle custom1 custom2" oneway="1"/>

    <edge id=":21432413_0" function="internal">
        <lane id=":21432413_0_0" index="0" allow="private emergency authority army vip passenger hov taxi bus coach delivery truck trailer motorcycle evehicle custom1 custom2" speed="25.00" length="3.25" shape="1669.86,2393.01 1670.72,2392.57 1671.29,2392.24 1671.84,2391.88 1672.62,2391.31"/>
    </edge>
    <edge id=":21432413_1" function="internal">
        <lane id=":21432413_1_0" index="0" allow="private emergency authority army vip passenger hov taxi bus coach delivery truck trailer motorcycle evehicle custom1 custom2" speed="27.78" length="3.24" shape="1671.89,2395.81 1674.51,2393.90"/>
        <lane id=":21432413_1_1" index="1" allow="private emergency authority army vip passenger hov taxi bus coach delivery truck trailer motorcycle evehicle custom1 custom2" speed="27.78" length="3.24" shape="1673.78,2398.39 1676.39,2396.49"/>
        <lane id=":21432413_1_2" index="2" allow="private emergency authority army vip passenger hov taxi bus coach delivery truck trailer motorcycle evehicle custom1 custom2" speed="27.78" length="3.24" shape="1675.66,2400.98 1678.27,2399.07"/>
    </edge>
    <edge id=":21432419_0" function="internal">
        <lane id=":21432419_0_0" index="0" allow="private emergency authority army vip passenger hov taxi bus coach delivery truck trailer motorcycle evehicle custom1 custom2" speed="20.83" length="0.54" shape="1544.24,2335.67 1544.19,2335.83 1544.17,2335.93 1544.16,2336.04 1544.17,2336.20"/>
    </edge>
    <edge id=":21432419_1" function="internal">
        <lane id=":21432419_1_0" index="0" allow="private emergency authority army vip passenger hov taxi bus coach delivery truck trailer motorcycle evehicle custom1 custom2" speed="19.44" length="1.44" shape="1544.24,2335.67 1543.12,2336.59"/>
    </edge>
    <edge id=":21432419_3" function="internal">
        <lane id=":21432419_3_0" index="0" allow="private emergency authority army vip passenger hov taxi bus coach delivery truck trailer motorcycle evehicle custom1 custom2" speed="19.44" length="3.23" shape="1543.12,2336.59 1542.24,2336.74 1541.59,2336.13 1541.17,2334.75"/>
    </edge>
    <edge id=":21432419_2" function="internal">
        <lane id=":21432419_2_0" index="0" allow="private emergency authority army vip passenger hov taxi bus coach delivery truck trailer motorcycle evehicle custom1 custom2" speed="16.66" length="1.62" shape="1540.92,2336.34 1540.94,2335.86 1540.97,2335.53 1541.04,2335.21 1541.17,2334.75"/>
    </edge>
    <edge id=":2314188136_0" function="internal">
        <lane id=":2314188136_0_0" index="0" allow="private emergency authority army vip passenger hov taxi bus coach delivery truck trailer motorcycle evehicle custom1 custom2" speed="27.78" length="0.30" shape="1251.70,2730.55 1251.46,2730.72"/>
        <lane id=":2314188136_0_1" index="1" allow="private emergency authority army vip passenger hov taxi bus coach delivery truck trailer motorcycle evehicle custom1 custom2" speed="27.78" length="0.30" shape="1249.81,2727.96 1249.57,2728.14"/>
        <lane id=":2314188136_0_2" index="2" allow="private emergency authority army vip passenger hov taxi bus coach delivery truck trailer motorcycle evehicle custom1 custom2" speed="27.78" length="0.30" shape="1247.92,2725.38 1247.67,2725.56"/>
    </edge>
    <edge id=":2314229789_0" function="internal">
        <lane id=":2314229789_0_0" index="0" allow="private emergency authority army vip passenger hov taxi bus coach delivery truck trailer motorcycle evehicle custom1 custom2" speed="27.78" length="7.96" shape="1836.88,2289.85 1844.01,2286.16"/>
        <lane id=":2314229789_0_1" index="1" allow="private emergency authority army vip passenger hov taxi bus coach delivery truck trailer motorcycle evehicle custom1 custom2" speed="27.78" length="7.96" shape="1838.38,2292.67 1845.45,2289.02"/>
        <lane id=":2314229789_0_2" index="2" allow="private emergency authority army vip passenger hov taxi bus coach delivery truck trailer motorcycle evehicle custom1 custom2" speed="27.78" length="7.96" shape="1839.88,2295.50 1846.88,2291.88"/>
    </edge>
    <edge id=":2620251425_0" function="internal">
        <lane id=":2620251425_0_0" index="0" allow="private emergency authority army vip passenger hov taxi bus coach delivery truck trailer motorcycle evehicle custom1 custom2" speed="19.44" length="7.49" shape="1648.38,2228.89 1642.45,2233.46"/>
    </edge>
    <edge id=":2620251425_1" function="internal">
        <lane id=":2620251425_1_0" index="0" allow="private emergency authority army vip passenger hov taxi bus coach delivery truck trailer motorcycle evehicle custom1 custom2" speed="19.44" length="1.44" shape="1648.38,2228.89 1646.94,2228.93"/>
    </edge>
    <edge id=":2620251425_5" function="internal">
        <lane id=":2620251425_5_0" index="0" allow="private emergency authority army vip passenger hov taxi bus coach delivery truck trailer motorcycle evehicle custom1 custom2" speed="19.44" length="3.23" shape="1646.94,2228.93 1646.15,2228.51 1646.01,2227.63 1646.52,2226.28"/>
    </edge>
    <edge id=":2620251425_2" function="internal">
        <lane id=":2620251425_2_0" index="0" allow="private emergency authority army vip passenger hov taxi bus coach delivery truck trailer motorcycle evehicle custom1 custom2" speed="19.44" length="8.22" shape="1640.40,2231.01 1641.95,2229.06 1642.46,2227.24 1643.00,2225.47 1644.67,2223.67"/>
        <lane id=":2620251425_2_1" index="1" allow="private emergency authority army vip passenger hov taxi bus coach delivery truck trailer motorcycle evehicle custom1 custom2" speed="19.44" length="8.22" shape="1640.40,2231.01 1646.52,2226.28"/>
    </edge>
    <edge id=":2620251425_4" function="internal">
        <lane id=":2620251425_4_0" index="0" allow="private emergency authority army vip passenger hov taxi bus coach delivery truck trailer motorcycle evehicle custom1 custom2" speed="19.44" length="1.44" shape="1640.40,2231.01 1641.83,2230.85"/>
    </edge>
    <edge id=":2620251425_6" function="internal">
        <lane id=":2620251425_6_0" index="0" allow="private emergency authority army vip passenger hov taxi bus coach delivery truck trailer motorcycle evehicle custom1 custom2" speed="19.44" length="3.23" shape="1641.83,2230.85 1642.65,2231.21 1642.86,2232.08 1642.45,2233.46"/>
    </edge>
    <edge id=":2699976596_0" function="internal">
        <lane id=":2699976596_0_0" index="0" allow="private emergency authority army vip passenger hov taxi bus coach delivery truck trailer motorcycle evehicle custom1 custom2" speed="27.78" length="8.20" shape="1368.62,2615.75 1370.31,2613.88 1370.91,2612.08 1371.52,2610.28 1373.23,2608.44"/>
        <lane id=":2699976596_0_1" index="1" allow="private emergency authority army vip passenger hov taxi bus coach delivery truck trailer motorcycle evehicle custom1 custom2" speed="27.78" length="8.20" shape="1368.62,2615.75 1375.10,2611.03"/>
        <lane id=":2699976596_0_2" index="2" allow="private emergency authority army vip passenger hov taxi bus coach delivery truck trailer motorcycle evehicle custom1 custom2" speed="27.78" length="8.20" shape="1370.51,2618.33 1376.97,2613.63"/>
        <lane id=":2699976596_0_3" index="3" allow="private emergency authority army vip passenger hov taxi bus coach delivery truck trailer motorcycle evehicle custom1 custom2" speed="27.78" length="8.20" shape="1372.40,2620.90 1378.84,2616.22"/>
    </edge>
    <edge id=":2699976598_0" function="internal">
        <lane id=":2699976598_0_0" index="0" allow="private emergency authority army vip passenger hov taxi bus coach delivery truck trailer motorcycle evehicle custom1 custom2" speed="27.78" length="8.00" shape="1391.74,2628.32 1385.29,2633.04"/>
        <lane id=":2699976598_0_1" index="1" allow="private emergency authority army vip passenger hov taxi bus coach delivery truck trailer motorcycle evehicle custom1 custom2" speed="27.78" length="8.00" shape="1389.86,2625.74 1383.40,2630.46"/>
        <lane id=":2699976598_0_2" index="2" allow="private emergency authority army vip passenger hov taxi bus coach delivery truck trailer motorcycle evehicle custom1 custom2" speed="27.78" length="8.00" shape="1387.97,2623.15 1381.51,2627.87"/>
    </edge>
    <edge id=":27474176_0" function="internal">
        <lane id=":27474176_0_0" index="0" allow="private emergency authority army vip passenger hov taxi bus coach delivery truck trailer motorcycle evehicle custom1 custom2" speed="27.78" length="8.00" shape="1880.71,2292.93 1878.81,2294.36 1877.99,2295.97 1877.20,2297.62 1875.36,2299.18"/>
        <lane id=":27474176_0_1" index="1" allow="private emergency authority army vip passenger hov taxi bus coach delivery truck trailer motorcycle evehicle custom1 custom2" speed="27.78" length="8.00" shape="1880.71,2292.93 1873.84,2296.36"/>
        <lane id=":27474176_0_2" index="2" allow="private emergency authority army vip passenger hov taxi bus coach delivery truck trailer motorcycle evehicle custom1 custom2" speed="27.78" length="8.00" shape="1879.36,2290.03 1872.33,2293.54"/>
        <lane id=":27474176_0_3" index="3" allow="private emergency authority army vip passenger hov taxi bus coach delivery truck trailer motorcycle evehicle custom1 custom2" speed="27.78" length="8.00" shape="1878.02,2287.12 1870.81,2290.73"/>
    </edge>
    <edge id=":32500272_0" function="internal">
        <lane id=":32500272_0_0" index="0" allow="private emergency authority army vip passenger hov taxi bus coach delivery truck trailer motorcycle evehicle custom1 custom2" speed="16.66" length="10.08" shape="1630.47,2486.25 1630.35,2488.73 1630.63,2490.42 1631.31,2492.05 1632.40,2494.33"/>
        <lane id=":32500272_0_1" index="1" allow="private emergency authority army vip passenger hov taxi bus coach delivery truck trailer motorcycle evehicle custom1 custom2" speed="16.66" length="10.08" shape="1630.47,2486.25 1629.83,2489.10 1629.06,2491.10 1628.75,2493.03 1629.49,2495.65"/>
        <lane id=":32500272_0_2" index="2" allow="private emergency authority army vip passenger hov taxi bus coach delivery truck trailer motorcycle evehicle custom1 custom2" speed="16.66" length="10.08" shape="1630.47,2486.25 1629.31,2489.30 1627.44,2491.53 1626.11,2493.81 1626.57,2496.97"/>
    </edge>
    <edge id=":32500275_0" function="internal">
        <lane id=":32500275_0_0" index="0" allow="private emergency authority army vip passenger hov taxi bus coach delivery truck trailer motorcycle evehicle custom1 custom2" speed="20.83" length="0.61" shape="1627.59,2527.55 1627.49,2527.40 1627.41,2527.30 1627.31,2527.22 1627.16,2527.12"/>
    </edge>
    <edge id=":32500343_0" function="internal">
        <lane id=":32500343_0_0" index="0" allow="private emergency authority army vip passenger hov taxi bus coach delivery truck trailer motorcycle evehicle custom1 custom2" speed="25.00" length="3.22" shape="1534.18,2528.51 1533.34,2528.96 1532.77,2529.29 1532.23,2529.66 1531.45,2530.22"/>
    </edge>
    <edge id=":32500343_1" function="internal">
        <lane id=":32500343_1_0" index="0" allow="private emergency authority army vip passenger hov taxi bus coach delivery truck trailer motorcycle evehicle custom1 custom2" speed="27.78" length="3.24" shape="1532.19,2525.72 1529.57,2527.64"/>
        <lane id=":32500343_1_1" index="1" allow="private emergency authority army vip passenger hov taxi bus coach delivery truck trailer motorcycle evehicle custom1 custom2" speed="27.78" length="3.24" shape="1530.30,2523.14 1527.68,2525.05"/>
        <lane id=":32500343_1_2" index="2" allow="private emergency authority army vip passenger hov taxi bus coach delivery truck trailer motorcycle evehicle custom1 custom2" speed="27.78" length="3.24" shape="1528.40,2520.56 1525.79,2522.47"/>
    </edge>
    <edge id=":34160979_0" function="internal">
        <lane id=":34160979_0_0" index="0" allow="private emergency authority army vip passenger hov taxi bus coach delivery truck trailer motorcycle evehicle custom1 custom2" speed="20.84" length="3.16" shape="1484.65,2528.06 1485.41,2527.51 1485.92,2527.12 1486.41,2526.70 1487.11,2526.08"/>
    </edge>
    <edge id=":34160979_1" function="internal">
        <lane id=":34160979_1_0" index="0" allow="private emergency authority army vip passenger hov taxi bus coach delivery truck trailer motorcycle evehicle custom1 custom2" speed="27.78" length="3.20" shape="1486.52,2530.65 1489.10,2528.78"/>
        <lane id=":34160979_1_1" index="1" allow="private emergency authority army vip passenger hov taxi bus coach delivery truck trailer motorcycle evehicle custom1 custom2" speed="27.78" length="3.20" shape="1488.39,2533.25 1490.98,2531.37"/>
        <lane id=":34160979_1_2" index="2" allow="private emergency authority army vip passenger hov taxi bus coach delivery truck trailer motorcycle evehicle custom1 custom2" speed="27.78" length="3.20" shape="1490.26,2535.84 1492.86,2533.96"/>
    </edge>
    <edge id=":9671124_0" function="internal">
        <lane id=":9671124_0_0" index="0" allow="private emergency authority army vip passenger hov taxi bus coach delivery truck trailer motorcycle evehicle custom1 custom2" speed="20.84" length="3.40" shape="1653.76,2440.57 1652.94,2441.16 1652.41,2441.61 1651.93,2442.11 1651.29,2442.88"/>
    </edge>
    <edge id=":9671124_1" function="internal">
        <lane id=":9671124_1_0" index="0" allow="private emergency authority army vip passenger hov taxi bus coach delivery truck trailer motorcycle evehicle custom1 custom2" speed="27.78" length="3.45" shape="1651.89,2437.97 1649.12,2439.98"/>
        <lane id=":9671124_1_1" index="1" allow="private emergency authority army vip passenger hov taxi bus coach delivery truck trailer motorcycle evehicle custom1 custom2" speed="27.78" length="3.45" shape="1650.02,2435.37 1647.23,2437.40"/>
        <lane id=":9671124_1_2" index="2" allow="private emergency authority army vip passenger hov taxi bus coach delivery truck trailer motorcycle evehicle custom1 custom2" speed="27.78" length="3.45" shape="1648.15,2432.78 1645.34,2434.82"/>
    </edge>

    <edge id="-24498410#1" from="cluster_21432412_32500298" to="2620251425" priority="12" type="highway.motorway_link" shape="1730.07,2190.91 1716.16,2193.83 1703.79,2197.25 1692.19,2200.81 1677.96,2207.44 1663.01,2215.74 1655.18,2222.09 1644.32,2229.81">
        <lane id="-24498410#1_0" index="0" allow="private emergency authority army vip passenger hov taxi bus coach delivery truck trailer motorcycle evehicle custom1 custom2" speed="19.44" length="96.43" shape="1735.82,2191.34 1716.54,2195.39 1704.24,2198.79 1692.77,2202.31 1678.69,2208.87 1663.91,2217.07 1656.15,2223.36 1648.38,2228.89">
            <param key="origId" value="24498410"/>
        </lane>
    </edge>
    <edge id="-256366919" from="21432419" to="2620251425" priority="12" type="highway.motorway_link" shape="1542.55,2335.72 1546.82,2321.59 1551.97,2310.52 1559.61,2300.43 1569.05,2290.54 1579.26,2281.75 1620.16,2250.05 1644.32,2229.81">
        <lane id="-256366919_0" index="0" allow="private emergency authority army vip passenger hov taxi bus coach delivery truck trailer motorcycle evehicle custom1 custom2" speed="19.44" length="146.65" shape="1541.17,2334.75 1545.32,2321.02 1550.59,2309.69 1558.39,2299.39 1567.95,2289.38 1578.25,2280.51 1619.16,2248.80 1640.40,2231.01">
            <param key="origId" value="256366919 256366918"/>
        </lane>
    </edge>
    <edge id="151495018" from="9671124" to="32500272" priority="12" type="highway.motorway_link" spreadType="center" shape="1652.37,2441.57 1636.92,2460.32 1631.80,2473.61 1630.31,2487.76 1631.99,2501.17">
        <lane id="151495018_0" index="0" allow="private emergency authority army vip passenger hov taxi bus coach delivery truck trailer motorcycle evehicle custom1 custom2" speed="13.89" length="49.55" shape="1651.29,2442.88 1636.92,2460.32 1631.80,2473.61 1630.47,2486.25">
            <param key="origId" value="151495018"/>
        </lane>
    </edge>
    <edge id="151495020" from="cluster_1643085231_21432440_32500280_32500282" to="32500275" priority="12" type="highway.motorway_link" spreadType="center" shape="1665.60,2583.79 1627.42,2527.29">
        <lane id="151495020_0" index="0" allow="private emergency authority army vip passenger hov taxi bus coach delivery truck trailer motorcycle evehicle custom1 custom2" speed="19.44" length="71.72" shape="1667.75,2586.97 1627.59,2527.55">
            <param key="origId" value="151495020"/>
        </lane>
    </edge>
    <edge id="151495034" from="34160979" to="21432419" priority="12" type="highway.motorway_link" spreadType="center" shape="1485.92,2527.14 1530.32,2487.67 1537.47,2477.20 1541.40,2469.17 1544.34,2461.13 1546.60,2454.96 1548.30,2448.80 1549.78,2442.39 1550.42,2435.94 1551.00,2427.12 1550.58,2418.47 1545.42,2384.91 1542.41,2368.19 1540.14,2353.89 1540.96,2335.51">
        <lane id="151495034_0" index="0" allow="private emergency authority army vip passenger hov taxi bus coach delivery truck trailer motorcycle evehicle custom1 custom2" speed="13.89" length="214.51" shape="1487.11,2526.08 1530.32,2487.67 1537.47,2477.20 1541.40,2469.17 1544.34,2461.13 1546.60,2454.96 1548.30,2448.80 1549.78,2442.39 1550.42,2435.94 1551.00,2427.12 1550.58,2418.47 1545.42,2384.91 1542.41,2368.19 1540.14,2353.89 1540.92,2336.34">
            <param key="origId" value="151495034"/>
        </lane>
    </edge>
    <edge id="151495040" from="9671124" to="32500343" name="Südlicher Berliner Ring" priority="13" type="highway.motorway" spreadType="center">
        <lane id="151495040_0" index="0" allow="private emergency authority army vip passenger hov taxi bus coach delivery truck trailer motorcycle evehicle custom1 custom2" speed="27.78" length="145.00" shape="1649.12,2439.98 1532.19,2525.72">
            <param key="origId" value="151495040"/>
        </lane>
        <lane id="151495040_1" index="1" allow="private emergency authority army vip passenger hov taxi bus coach delivery truck trailer motorcycle evehicle custom1 custom2" speed="27.78" length="145.00" shape="1647.23,2437.40 1530.30,2523.14">
            <param key="origId" value="151495040"/>
        </lane>
        <lane id="151495040_2" index="2" allow="private emergency authority army vip passenger hov taxi bus coach delivery truck trailer motorcycle evehicle custom1 custom2" speed="27.78" length="145.00" shape="1645.34,2434.82 1528.40,2520.56">
            <param key="origId" value="151495040"/>
        </lane>
    </edge>
    <edge id="222448597#0" from="32500272" to="cluster_1643085231_21432440_32500280_32500282" priority="12" type="highway.motorway_link" spreadType="center" shape="1631.99,2501.17 1638.29,2515.06 1646.51,2530.32 1662.93,2556.42 1674.62,2574.97">
        <lane id="222448597#0_0" index="0" allow="private emergency authority army vip passenger hov taxi bus coach delivery truck trailer motorcycle evehicle custom1 custom2" speed="19.44" length="97.68" shape="1632.40,2494.33 1641.16,2513.64 1649.28,2528.71 1665.64,2554.72 1680.67,2578.58">
            <param key="origId" value="222448597"/>
        </lane>
        <lane id="222448597#0_1" index="1" allow="private emergency authority army vip passenger hov taxi bus coach delivery truck trailer motorcycle evehicle custom1 custom2" speed="19.44" length="97.68" shape="1629.49,2495.65 1638.29,2515.06 1646.51,2530.32 1662.93,2556.42 1677.97,2580.28">
            <param key="origId" value="222448597"/>
        </lane>
        <lane id="222448597#0_2" index="2" allow="private emergency authority army vip passenger hov taxi bus coach delivery truck trailer motorcycle evehicle custom1 custom2" speed="19.44" length="97.68" shape="1626.57,2496.97 1635.42,2516.48 1643.74,2531.93 1660.22,2558.12 1675.26,2581.99">
            <param key="origId" value="222448597"/>
        </lane>
    </edge>
    <edge id="240042212" from="27474176" to="9671124" name="Südlicher Berliner Ring" priority="13" type="highway.motorway" spreadType="center" shape="1876.53,2293.10 1813.69,2326.90 1731.30,2378.89 1649.57,2437.67">
        <lane id="240042212_0" index="0" allow="private emergency authority army vip passenger hov taxi bus coach delivery truck trailer motorcycle evehicle custom1 custom2" speed="27.78" length="263.83" shape="1875.36,2299.18 1816.11,2331.05 1733.98,2382.87 1653.76,2440.57">
            <param key="origId" value="240042212"/>
        </lane>
        <lane id="240042212_1" index="1" allow="private emergency authority army vip passenger hov taxi bus coach delivery truck trailer motorcycle evehicle custom1 custom2" speed="27.78" length="263.83" shape="1873.84,2296.36 1814.50,2328.28 1732.19,2380.22 1651.89,2437.97">
            <param key="origId" value="240042212"/>
        </lane>
        <lane id="240042212_2" index="2" allow="private emergency authority army vip passenger hov taxi bus coach delivery truck trailer motorcycle evehicle custom1 custom2" speed="27.78" length="263.83" shape="1872.33,2293.54 1812.88,2325.52 1730.41,2377.56 1650.02,2435.37">
            <param key="origId" value="240042212"/>
        </lane>
        <lane id="240042212_3" index="3" allow="private emergency authority army vip passenger hov taxi bus coach delivery truck trailer motorcycle evehicle custom1 custom2" speed="27.78" length="263.83" shape="1870.81,2290.73 1811.27,2322.75 1728.62,2374.91 1648.15,2432.78">
            <param key="origId" value="240042212"/>
        </lane>
    </edge>
    <edge id="24498409" from="21432419" to="21432413" priority="12" type="highway.motorway_link" spreadType="center" shape="1544.14,2335.52 1544.93,2354.42 1548.46,2369.69 1556.66,2386.69 1568.63,2399.65 1583.86,2409.03 1599.12,2413.93 1615.44,2415.42 1629.73,2413.57 1671.33,2392.26">
        <lane id="24498409_0" index="0" allow="private emergency authority army vip passenger hov taxi bus coach delivery truck trailer motorcycle evehicle custom1 custom2" speed="22.22" length="180.23" shape="1544.17,2336.20 1544.93,2354.42 1548.46,2369.69 1556.66,2386.69 1568.63,2399.65 1583.86,2409.03 1599.12,2413.93 1615.44,2415.42 1629.73,2413.57 1669.86,2393.01">
            <param key="origId" value="24498409"/>
        </lane>
    </edge>
    <edge id="24498410#0" from="2620251425" to="cluster_21432412_32500298" priority="12" type="highway.motorway_link" shape="1644.32,2229.81 1655.18,2222.09 1663.01,2215.74 1677.96,2207.44 1692.19,2200.81 1703.79,2197.25 1716.16,2193.83 1730.07,2190.91">
        <lane id="24498410#0_0" index="0" allow="private emergency authority army vip passenger hov taxi bus coach delivery truck trailer motorcycle evehicle custom1 custom2" speed="19.44" length="98.40" shape="1644.67,2223.67 1652.27,2218.27 1660.31,2211.75 1675.78,2203.16 1690.46,2196.32 1702.45,2192.64 1715.03,2189.16 1734.51,2185.07">
            <param key="origId" value="24498410"/>
        </lane>
        <lane id="24498410#0_1" index="1" allow="private emergency authority army vip passenger hov taxi bus coach delivery truck trailer motorcycle evehicle custom1 custom2" speed="19.44" length="98.40" shape="1646.52,2226.28 1654.21,2220.82 1662.11,2214.41 1677.23,2206.01 1691.61,2199.31 1703.34,2195.71 1715.78,2192.27 1735.17,2188.21">
            <param key="origId" value="24498410"/>
        </lane>
    </edge>
    <edge id="256366918" from="2620251425" to="21432419" priority="12" type="highway.motorway_link" shape="1644.32,2229.81 1620.16,2250.05 1579.26,2281.75 1569.05,2290.54 1559.61,2300.43 1551.97,2310.52 1546.82,2321.59 1542.55,2335.72">
        <lane id="256366918_0" index="0" allow="private emergency authority army vip passenger hov taxi bus coach delivery truck trailer motorcycle evehicle custom1 custom2" speed="19.44" length="144.79" shape="1642.45,2233.46 1621.16,2251.30 1580.27,2282.99 1570.15,2291.70 1560.83,2301.47 1553.35,2311.35 1548.32,2322.16 1544.24,2335.67">
            <param key="origId" value="256366918 256366919"/>
        </lane>
    </edge>
    <edge id="264306385" from="2699953807" to="2699976596" name="Südlicher Berliner Ring" priority="13" type="highway.motorway" spreadType="center" shape="330.80,3159.89 335.00,3159.72 381.30,3156.61 427.96,3151.81 475.41,3145.11 525.91,3135.70 602.95,3114.58 663.41,3093.54 703.62,3076.24 765.51,3047.13 802.62,3026.72 826.71,3012.52 860.92,2989.85 1109.39,2808.47 1270.39,2691.12 1304.18,2667.05 1373.73,2615.96">
        <lane id="264306385_0" index="0" allow="private emergency authority army vip passenger hov taxi bus coach delivery truck trailer motorcycle evehicle custom1 custom2" speed="27.78" length="1194.87" shape="330.67,3156.69 334.83,3156.52 381.03,3153.42 427.57,3148.63 474.89,3141.95 525.19,3132.58 602.00,3111.52 662.25,3090.56 702.31,3073.32 764.06,3044.28 801.04,3023.94 825.01,3009.81 859.09,2987.22 1107.50,2805.88 1268.52,2688.52 1302.30,2664.46 1368.62,2615.75">
            <param key="origId" value="264306385"/>
        </lane>
        <lane id="264306385_1" index="1" allow="private emergency authority army vip passenger hov taxi bus coach delivery truck trailer motorcycle evehicle custom1 custom2" speed="27.78" length="1194.87" shape="330.80,3159.89 335.00,3159.72 381.30,3156.61 427.96,3151.81 475.41,3145.11 525.91,3135.70 602.95,3114.58 663.41,3093.54 703.62,3076.24 765.51,3047.13 802.62,3026.72 826.71,3012.52 860.92,2989.85 1109.39,2808.47 1270.39,2691.12 1304.18,2667.05 1370.51,2618.33">
            <param key="origId" value="264306385"/>
        </lane>
        <lane id="264306385_2" index="2" allow="private emergency authority army vip passenger hov taxi bus coach delivery truck trailer motorcycle evehicle custom1 custom2" speed="27.78" length="1194.87" shape="330.93,3163.09 335.17,3162.92 381.57,3159.80 428.35,3154.99 475.93,3148.27 526.63,3138.82 603.90,3117.64 664.57,3096.52 704.93,3079.16 766.96,3049.98 804.20,3029.50 828.41,3015.23 862.75,2992.48 1111.28,2811.06 1272.26,2693.72 1306.06,2669.64 1372.40,2620.90">
            <param key="origId" value="264306385"/>
        </lane>
    </edge>
    <edge id="264308373" from="2314188136" to="1643085474" name="Südlicher Berliner Ring" priority="13" type="highway.motorway" spreadType="center" shape="1249.69,2728.05 1123.47,2820.83 872.16,3001.04 835.54,3024.70 812.34,3037.90 773.24,3060.48 728.30,3082.73 704.95,3093.58 682.14,3103.55 612.64,3127.64 520.15,3151.82 476.68,3160.49 436.08,3166.10 392.23,3170.95 334.19,3173.89">
        <lane id="264308373_0" index="0" allow="private emergency authority army vip passenger hov taxi bus coach delivery truck trailer motorcycle evehicle custom1 custom2" speed="27.78" length="1038.68" shape="1251.46,2730.72 1125.35,2823.42 873.96,3003.69 837.20,3027.44 813.93,3040.68 774.75,3063.30 729.68,3085.62 706.27,3096.50 683.31,3106.53 613.57,3130.70 520.87,3154.94 477.21,3163.65 436.47,3169.28 392.49,3174.14 334.35,3177.09">
            <param key="origId" value="264308373"/>
        </lane>
        <lane id="264308373_1" index="1" allow="private emergency authority army vip passenger hov taxi bus coach delivery truck trailer motorcycle evehicle custom1 custom2" speed="27.78" length="1038.68" shape="1249.57,2728.14 1123.47,2820.83 872.16,3001.04 835.54,3024.70 812.34,3037.90 773.24,3060.48 728.30,3082.73 704.95,3093.58 682.14,3103.55 612.64,3127.64 520.15,3151.82 476.68,3160.49 436.08,3166.10 392.23,3170.95 334.19,3173.89">
            <param key="origId" value="264308373"/>
        </lane>
        <lane id="264308373_2" index="2" allow="private emergency authority army vip passenger hov taxi bus coach delivery truck trailer motorcycle evehicle custom1 custom2" speed="27.78" length="1038.68" shape="1247.67,2725.56 1121.59,2818.24 870.36,2998.39 833.88,3021.96 810.75,3035.12 771.73,3057.66 726.92,3079.84 703.63,3090.66 680.97,3100.57 611.71,3124.58 519.43,3148.70 476.15,3157.33 435.69,3162.92 391.97,3167.76 334.03,3170.69">
            <param key="origId" value="264308373"/>
        </lane>
    </edge>
    <edge id="264308374" from="32500343" to="2699976598" name="Südlicher Berliner Ring" priority="13" type="highway.motorway" spreadType="center" shape="1529.89,2525.42 1387.57,2629.39">
        <lane id="264308374_0" index="0" allow="private emergency authority army vip passenger hov taxi bus coach delivery truck trailer motorcycle evehicle custom1 custom2" speed="27.78" length="170.68" acceleration="1" shape="1531.45,2530.22 1393.63,2630.91">
            <param key="origId" value="264308374"/>
        </lane>
        <lane id="264308374_1" index="1" allow="private emergency authority army vip passenger hov taxi bus coach delivery truck trailer motorcycle evehicle custom1 custom2" speed="27.78" length="170.68" shape="1529.57,2527.64 1391.74,2628.32">
            <param key="origId" value="264308374"/>
        </lane>
        <lane id="264308374_2" index="2" allow="private emergency authority army vip passenger hov taxi bus coach delivery truck trailer motorcycle evehicle custom1 custom2" speed="27.78" length="170.68" shape="1527.68,2525.05 1389.86,2625.74">
            <param key="origId" value="264308374"/>
        </lane>
        <lane id="264308374_3" index="3" allow="private emergency authority army vip passenger hov taxi bus coach delivery truck trailer motorcycle evehicle custom1 custom2" speed="27.78" length="170.68" shape="1525.79,2522.47 1387.97,2623.15">
            <param key="origId" value="264308374"/>
        </lane>
    </edge>
    <edge id="264308375" from="2699976596" to="34160979" name="Südlicher Berliner Ring" priority="13" type="highway.motorway" spreadType="center" shape="1372.79,2614.67 1488.73,2531.03">
        <lane id="264308375_0" index="0" allow="private emergency authority army vip passenger hov taxi bus coach delivery truck trailer motorcycle evehicle custom1 custom2" speed="27.78" length="137.39" shape="1373.23,2608.44 1484.65,2528.06">
            <param key="origId" value="264308375"/>
        </lane>
        <lane id="264308375_1" index="1" allow="private emergency authority army vip passenger hov taxi bus coach delivery truck trailer motorcycle evehicle custom1 custom2" speed="27.78" length="137.39" shape="1375.10,2611.03 1486.52,2530.65">
            <param key="origId" value="264308375"/>
        </lane>
        <lane id="264308375_2" index="2" allow="private emergency authority army vip passenger hov taxi bus coach delivery truck trailer motorcycle evehicle custom1 custom2" speed="27.78" length="137.39" shape="1376.97,2613.63 1488.39,2533.25">
            <param key="origId" value="264308375"/>
        </lane>
        <lane id="264308375_3" index="3" allow="private emergency authority army vip passenger hov taxi bus coach delivery truck trailer motorcycle evehicle custom1 custom2" speed="27.78" length="137.39" shape="1378.84,2616.22 1490.26,2535.84">
            <param key="origId" value="264308375"/>
        </lane>
    </edge>
    <edge id="264308376" from="2314229789" to="gneJ0" name="Südlicher Berliner Ring" priority="13" type="highway.motorway" spreadType="center" shape="1841.90,2290.80 1871.83,2275.75 1915.29,2255.83 1969.28,2234.93 2021.11,2216.43 2075.92,2203.77 2137.72,2191.83 2228.46,2178.83 2321.16,2166.96 2573.76,2135.12 2645.68,2126.55 2717.73,2116.82 2815.31,2104.44">
        <lane id="264308376_0" index="0" allow="private emergency authority army vip passenger hov taxi bus coach delivery truck trailer motorcycle evehicle custom1 custom2" speed="27.78" length="992.68" shape="1844.01,2286.16 1870.44,2272.87 1914.04,2252.88 1968.16,2231.93 2020.21,2213.35 2075.26,2200.64 2137.19,2188.67 2228.03,2175.66 2320.76,2163.79 2573.37,2131.94 2645.28,2123.38 2717.31,2113.65 2814.91,2101.27">
            <param key="origId" value="264308376"/>
        </lane>
        <lane id="264308376_1" index="1" allow="private emergency authority army vip passenger hov taxi bus coach delivery truck trailer motorcycle evehicle custom1 custom2" speed="27.78" length="992.68" shape="1845.45,2289.02 1871.83,2275.75 1915.29,2255.83 1969.28,2234.93 2021.11,2216.43 2075.92,2203.77 2137.72,2191.83 2228.46,2178.83 2321.16,2166.96 2573.76,2135.12 2645.68,2126.55 2717.73,2116.82 2815.31,2104.44">
            <param key="origId" value="264308376"/>
        </lane>
        <lane id="264308376_2" index="2" allow="private emergency authority army vip passenger hov taxi bus coach delivery truck trailer motorcycle evehicle custom1 custom2" speed="27.78" length="992.68" shape="1846.88,2291.88 1873.22,2278.63 1916.54,2258.78 1970.40,2237.93 2022.01,2219.51 2076.58,2206.90 2138.25,2194.99 2228.89,2182.00 2321.56,2170.13 2574.15,2138.30 2646.08,2129.72 2718.15,2119.99 2815.71,2107.61">
            <param key="origId" value="264308376"/>
        </lane>
    </edge>
    <edge id="264308383" from="34160979" to="21432413" name="Südlicher Berliner Ring" priority="13" type="highway.motorway" spreadType="center" shape="1489.66,2532.33 1541.36,2494.80 1675.10,2397.43">
        <lane id="264308383_0" index="0" allow="private emergency authority army vip passenger hov taxi bus coach delivery truck trailer motorcycle evehicle custom1 custom2" speed="27.78" length="226.05" shape="1489.10,2528.78 1539.48,2492.21 1671.89,2395.81">
            <param key="origId" value="264308383"/>
        </lane>
        <lane id="264308383_1" index="1" allow="private emergency authority army vip passenger hov taxi bus coach delivery truck trailer motorcycle evehicle custom1 custom2" speed="27.78" length="226.05" shape="1490.98,2531.37 1541.36,2494.80 1673.78,2398.39">
            <param key="origId" value="264308383"/>
        </lane>
        <lane id="264308383_2" index="2" allow="private emergency authority army vip passenger hov taxi bus coach delivery truck trailer motorcycle evehicle custom1 custom2" speed="27.78" length="226.05" shape="1492.86,2533.96 1543.24,2497.39 1675.66,2400.98">
            <param key="origId" value="264308383"/>
        </lane>
    </edge>
    <edge id="290296351" from="2314229781" to="27474176" name="Südlicher Berliner Ring" priority="13" type="highway.motorway" spreadType="center" shape="2817.12,2120.70 2721.15,2133.01 2648.65,2142.27 2517.21,2157.73 2321.91,2182.98 2228.35,2194.30 2140.59,2207.03 2078.20,2219.45 2027.08,2232.95 1973.80,2250.28 1922.76,2269.94 1875.77,2291.69">
        <lane id="290296351_0" index="0" allow="private emergency authority army vip passenger hov taxi bus coach delivery truck trailer motorcycle evehicle custom1 custom2" speed="27.78" length="957.07" shape="2817.53,2123.87 2721.56,2136.18 2649.04,2145.45 2517.60,2160.91 2322.31,2186.16 2228.77,2197.47 2141.13,2210.18 2078.92,2222.57 2027.98,2236.02 1974.87,2253.30 1924.01,2272.89 1880.71,2292.93">
            <param key="origId" value="290296351"/>
        </lane>
        <lane id="290296351_1" index="1" allow="private emergency authority army vip passenger hov taxi bus coach delivery truck trailer motorcycle evehicle custom1 custom2" speed="27.78" length="957.07" shape="2817.12,2120.70 2721.15,2133.01 2648.65,2142.27 2517.21,2157.73 2321.91,2182.98 2228.35,2194.30 2140.59,2207.03 2078.20,2219.45 2027.08,2232.95 1973.80,2250.28 1922.76,2269.94 1879.36,2290.03">
            <param key="origId" value="290296351"/>
        </lane>
        <lane id="290296351_2" index="2" allow="private emergency authority army vip passenger hov taxi bus coach delivery truck trailer motorcycle evehicle custom1 custom2" speed="27.78" length="957.07" shape="2816.71,2117.53 2720.74,2129.84 2648.26,2139.09 2516.82,2154.55 2321.51,2179.80 2227.93,2191.13 2140.05,2203.88 2077.48,2216.33 2026.18,2229.88 1972.73,2247.26 1921.51,2266.99 1878.02,2287.12">
            <param key="origId" value="290296351"/>
        </lane>
    </edge>
    <edge id="308396220" from="32500275" to="32500343" priority="12" type="highway.motorway_link" spreadType="center" shape="1627.42,2527.29 1614.24,2518.37 1604.78,2513.40 1591.99,2510.36 1578.57,2509.36 1567.70,2510.57 1532.72,2529.29">
        <lane id="308396220_0" index="0" allow="private emergency authority army vip passenger hov taxi bus coach delivery truck trailer motorcycle evehicle custom1 custom2" speed="22.22" length="101.85" shape="1627.16,2527.12 1614.24,2518.37 1604.78,2513.40 1591.99,2510.36 1578.57,2509.36 1567.70,2510.57 1534.18,2528.51">
            <param key="origId" value="308396220"/>
        </lane>
    </edge>
    <edge id="399250313" from="2699976598" to="2314188136" name="Südlicher Berliner Ring" priority="13" type="highway.motorway" spreadType="center">
        <lane id="399250313_0" index="0" allow="private emergency authority army vip passenger hov taxi bus coach delivery truck trailer motorcycle evehicle custom1 custom2" speed="27.78" length="165.39" shape="1385.29,2633.04 1251.70,2730.55">
            <param key="origId" value="399250313"/>
        </lane>
        <lane id="399250313_1" index="1" allow="private emergency authority army vip passenger hov taxi bus coach delivery truck trailer motorcycle evehicle custom1 custom2" speed="27.78" length="165.39" shape="1383.40,2630.46 1249.81,2727.96">
            <param key="origId" value="399250313"/>
        </lane>
        <lane id="399250313_2" index="2" allow="private emergency authority army vip passenger hov taxi bus coach delivery truck trailer motorcycle evehicle custom1 custom2" speed="27.78" length="165.39" shape="1381.51,2627.87 1247.92,2725.38">
            <param key="origId" value="399250313"/>
        </lane>
    </edge>
    <edge id="4054057" from="21432413" to="2314229789" name="Südlicher Berliner Ring" priority="13" type="highway.motorway" spreadType="center" shape="1674.15,2396.14 1721.60,2361.59 1786.40,2319.03 1811.92,2304.90 1841.15,2289.39">
        <lane id="4054057_0" index="0" allow="private emergency authority army vip passenger hov taxi bus coach delivery truck trailer motorcycle evehicle custom1 custom2" speed="27.78" length="192.89" acceleration="1" shape="1672.62,2391.31 1718.87,2357.64 1783.92,2314.92 1809.63,2300.68 1835.38,2287.02">
            <param key="origId" value="4054057"/>
        </lane>
        <lane id="4054057_1" index="1" allow="private emergency authority army vip passenger hov taxi bus coach delivery truck trailer motorcycle evehicle custom1 custom2" speed="27.78" length="192.89" shape="1674.51,2393.90 1720.69,2360.27 1785.57,2317.66 1811.16,2303.49 1836.88,2289.85">
            <param key="origId" value="4054057"/>
        </lane>
        <lane id="4054057_2" index="2" allow="private emergency authority army vip passenger hov taxi bus coach delivery truck trailer motorcycle evehicle custom1 custom2" speed="27.78" length="192.89" shape="1676.39,2396.49 1722.51,2362.91 1787.23,2320.40 1812.68,2306.31 1838.38,2292.67">
            <param key="origId" value="4054057"/>
        </lane>
        <lane id="4054057_3" index="3" allow="private emergency authority army vip passenger hov taxi bus coach delivery truck trailer motorcycle evehicle custom1 custom2" speed="27.78" length="192.89" shape="1678.27,2399.07 1724.33,2365.54 1788.88,2323.14 1814.21,2309.12 1839.88,2295.50">
            <param key="origId" value="4054057"/>
        </lane>
    </edge>

    <junction id="1643085474" type="dead_end" x="334.19" y="3173.89" incLanes="264308373_0 264308373_1 264308373_2" intLanes="" shape="334.43,3178.68 333.95,3169.10"/>
    <junction id="21432413" type="priority" x="1675.10" y="2397.43" incLanes="24498409_0 264308383_0 264308383_1 264308383_2" intLanes=":21432413_0_0 :21432413_1_0 :21432413_1_1 :21432413_1_2" shape="1679.22,2400.37 1671.68,2390.02 1670.78,2390.67 1670.45,2390.88 1670.12,2391.07 1669.70,2391.30 1669.13,2391.59 1670.59,2394.44 1670.95,2394.51 1676.60,2402.28">
        <request index="0" response="0000" foes="0000" cont="0"/>
        <request index="1" response="0000" foes="0000" cont="0"/>
        <request index="2" response="0000" foes="0000" cont="0"/>
        <request index="3" response="0000" foes="0000" cont="0"/>
    </junction>
    <junction id="21432419" type="priority" x="1542.55" y="2335.72" incLanes="256366918_0 151495034_0" intLanes=":21432419_0_0 :21432419_3_0 :21432419_2_0" shape="1539.32,2336.40 1545.77,2336.14 1539.64,2334.28 1539.43,2335.05 1539.38,2335.33 1539.35,2335.61 1539.34,2335.95">
        <request index="0" response="000" foes="000" cont="0"/>
        <request index="1" response="100" foes="100" cont="1"/>
        <request index="2" response="000" foes="010" cont="0"/>
    </junction>
    <junction id="2314188136" type="priority" x="1249.69" y="2728.05" incLanes="399250313_0 399250313_1 399250313_2" intLanes=":2314188136_0_0 :2314188136_0_1 :2314188136_0_2" shape="1252.64,2731.84 1246.98,2724.08 1246.73,2724.27 1252.41,2732.01">
        <request index="0" response="000" foes="000" cont="0"/>
        <request index="1" response="000" foes="000" cont="0"/>
        <request index="2" response="000" foes="000" cont="0"/>
    </junction>
    <junction id="2314229781" type="dead_end" x="2817.12" y="2120.70" incLanes="" intLanes="" shape="2816.51,2115.94 2817.73,2125.46"/>
    <junction id="2314229789" type="priority" x="1841.90" y="2290.80" incLanes="4054057_0 4054057_1 4054057_2 4054057_3" intLanes=":2314229789_0_0 :2314229789_0_1 :2314229789_0_2" shape="1847.60,2293.31 1843.29,2284.73 1840.17,2285.37 1838.94,2285.14 1837.72,2284.91 1836.33,2284.97 1834.63,2285.61 1840.63,2296.91">
        <request index="0" response="000" foes="000" cont="0"/>
        <request index="1" response="000" foes="000" cont="0"/>
        <request index="2" response="000" foes="000" cont="0"/>
    </junction>
    <junction id="2620251425" type="priority" x="1644.32" y="2229.81" incLanes="-24498410#1_0 -256366919_0" intLanes=":2620251425_0_0 :2620251425_5_0 :2620251425_2_0 :2620251425_2_1 :2620251425_6_0" shape="1649.31,2230.19 1643.74,2222.37 1641.78,2224.78 1641.48,2225.97 1641.19,2227.19 1640.59,2228.45 1639.37,2229.78 1643.48,2234.69">
        <request index="0" response="00000" foes="10000" cont="0"/>
        <request index="1" response="01100" foes="01100" cont="1"/>
        <request index="2" response="00000" foes="00010" cont="0"/>
        <request index="3" response="00000" foes="00010" cont="0"/>
        <request index="4" response="00001" foes="00001" cont="1"/>
    </junction>
    <junction id="2699953807" type="dead_end" x="330.80" y="3159.89" incLanes="" intLanes="" shape="330.99,3164.69 330.61,3155.09"/>
    <junction id="2699976596" type="priority" x="1373.73" y="2615.96" incLanes="264306385_0 264306385_1 264306385_2" intLanes=":2699976596_0_0 :2699976596_0_1 :2699976596_0_2 :2699976596_0_3" shape="1379.78,2617.52 1372.29,2607.14 1370.31,2609.59 1369.97,2610.79 1369.64,2611.98 1368.98,2613.20 1367.67,2614.46 1373.35,2622.19">
        <request index="0" response="0000" foes="0000" cont="0"/>
        <request index="1" response="0000" foes="0000" cont="0"/>
        <request index="2" response="0000" foes="0000" cont="0"/>
        <request index="3" response="0000" foes="0000" cont="0"/>
    </junction>
    <junction id="2699976598" type="priority" x="1386.63" y="2628.10" incLanes="264308374_0 264308374_1 264308374_2 264308374_3" intLanes=":2699976598_0_0 :2699976598_0_1 :2699976598_0_2" shape="1394.58,2632.20 1387.03,2621.86 1380.57,2626.58 1386.23,2634.34 1389.17,2633.22 1391.64,2633.32 1392.99,2633.06">
        <request index="0" response="000" foes="000" cont="0"/>
        <request index="1" response="000" foes="000" cont="0"/>
        <request index="2" response="000" foes="000" cont="0"/>
    </junction>
    <junction id="27474176" type="priority" x="1875.77" y="2291.69" incLanes="290296351_0 290296351_1 290296351_2" intLanes=":27474176_0_0 :27474176_0_1 :27474176_0_2 :27474176_0_3" shape="1881.38,2294.38 1877.35,2285.67 1870.05,2289.32 1876.12,2300.59 1878.25,2298.50 1878.71,2297.40 1879.17,2296.32 1879.96,2295.30">
        <request index="0" response="0000" foes="0000" cont="0"/>
        <request index="1" response="0000" foes="0000" cont="0"/>
        <request index="2" response="0000" foes="0000" cont="0"/>
        <request index="3" response="0000" foes="0000" cont="0"/>
    </junction>
    <junction id="32500272" type="priority" x="1631.99" y="2501.17" incLanes="151495018_0" intLanes=":32500272_0_0 :32500272_0_1 :32500272_0_2" shape="1625.12,2497.63 1633.86,2493.67 1632.59,2490.98 1632.22,2489.98 1632.01,2488.96 1631.97,2487.72 1632.10,2486.05 1628.84,2486.45 1628.18,2488.94 1627.06,2490.76 1625.83,2492.23 1624.86,2493.65 1624.50,2495.35">
        <request index="0" response="000" foes="000" cont="0"/>
        <request index="1" response="000" foes="000" cont="0"/>
        <request index="2" response="000" foes="000" cont="0"/>
    </junction>
    <junction id="32500275" type="priority" x="1627.42" y="2527.29" incLanes="151495020_0" intLanes=":32500275_0_0" shape="1626.27,2528.44 1628.92,2526.65 1628.66,2526.28 1628.55,2526.16 1628.43,2526.05 1628.28,2525.94 1628.06,2525.79">
        <request index="0" response="0" foes="0" cont="0"/>
    </junction>
    <junction id="32500343" type="priority" x="1528.95" y="2524.13" incLanes="308396220_0 151495040_0 151495040_1 151495040_2" intLanes=":32500343_0_0 :32500343_1_0 :32500343_1_1 :32500343_1_2" shape="1534.93,2529.92 1533.42,2527.10 1533.13,2527.01 1527.46,2519.27 1524.85,2521.18 1532.40,2531.51 1533.30,2530.87 1533.62,2530.65 1533.96,2530.45 1534.37,2530.22">
        <request index="0" response="0000" foes="0000" cont="0"/>
        <request index="1" response="0000" foes="0000" cont="0"/>
        <request index="2" response="0000" foes="0000" cont="0"/>
        <request index="3" response="0000" foes="0000" cont="0"/>
    </junction>
    <junction id="34160979" type="priority" x="1489.66" y="2532.33" incLanes="264308375_0 264308375_1 264308375_2 264308375_3" intLanes=":34160979_0_0 :34160979_1_0 :34160979_1_1 :34160979_1_2" shape="1493.80,2535.26 1488.16,2527.49 1488.17,2527.28 1486.05,2524.89 1485.21,2525.62 1484.91,2525.87 1484.61,2526.11 1484.23,2526.39 1483.71,2526.76 1491.20,2537.14">
        <request index="0" response="0000" foes="0000" cont="0"/>
        <request index="1" response="0000" foes="0000" cont="0"/>
        <request index="2" response="0000" foes="0000" cont="0"/>
        <request index="3" response="0000" foes="0000" cont="0"/>
    </junction>
    <junction id="9671124" type="priority" x="1648.63" y="2436.37" incLanes="240042212_0 240042212_1 240042212_2 240042212_3" intLanes=":9671124_0_0 :9671124_1_0 :9671124_1_1 :9671124_1_2" shape="1654.69,2441.87 1647.22,2431.48 1644.39,2433.53 1650.07,2441.27 1650.05,2441.87 1652.52,2443.90 1653.24,2443.06 1653.51,2442.78 1653.80,2442.53 1654.18,2442.24">
        <request index="0" response="0000" foes="0000" cont="0"/>
        <request index="1" response="0000" foes="0000" cont="0"/>
        <request index="2" response="0000" foes="0000" cont="0"/>
        <request index="3" response="0000" foes="0000" cont="0"/>
    </junction>
    <junction id="cluster_1643085231_21432440_32500280_32500282" type="dead_end" x="1673.32" y="2583.21" incLanes="222448597#0_0 222448597#0_1 222448597#0_2" intLanes="" shape="1669.08,2586.08 1666.43,2587.87 1682.03,2577.72 1673.91,2582.84"/>
    <junction id="cluster_21432412_32500298" type="dead_end" x="1735.58" y="2190.18" incLanes="24498410#0_0 24498410#0_1" intLanes="" shape="1735.49,2189.77 1734.18,2183.51 1735.49,2189.77"/>
    <junction id="gneJ0" type="dead_end" x="2815.31" y="2104.44" incLanes="264308376_0 264308376_1 264308376_2" intLanes="" shape="2814.71,2099.68 2815.91,2109.20"/>

    <junction id=":21432419_3_0" type="internal" x="1543.12" y="2336.59" incLanes=":21432419_1_0 151495034_0" intLanes=":21432419_2_0"/>
    <junction id=":2620251425_5_0" type="internal" x="1646.94" y="2228.93" incLanes=":2620251425_1_0 -256366919_0" intLanes=":2620251425_2_0 :2620251425_2_1"/>
    <junction id=":2620251425_6_0" type="internal" x="1641.83" y="2230.85" incLanes=":2620251425_4_0 -24498410#1_0" intLanes=":2620251425_0_0"/>

    <connection from="-24498410#1" to="256366918" fromLane="0" toLane="0" via=":2620251425_0_0" dir="s" state="M"/>
    <connection from="-24498410#1" to="24498410#0" fromLane="0" toLane="1" via=":2620251425_1_0" dir="t" state="m"/>
    <connection from="-256366919" to="24498410#0" fromLane="0" toLane="0" via=":2620251425_2_0" dir="s" state="M"/>
    <connection from="-256366919" to="24498410#0" fromLane="0" toLane="1" via=":2620251425_2_1" dir="s" state="M"/>
    <connection from="-256366919" to="256366918" fromLane="0" toLane="0" via=":2620251425_4_0" dir="t" state="m"/>
    <connection from="151495018" to="222448597#0" fromLane="0" toLane="0" via=":32500272_0_0" dir="s" state="M"/>
    <connection from="151495018" to="222448597#0" fromLane="0" toLane="1" via=":32500272_0_1" dir="s" state="M"/>
    <connection from="151495018" to="222448597#0" fromLane="0" toLane="2" via=":32500272_0_2" dir="s" state="M"/>
    <connection from="151495020" to="308396220" fromLane="0" toLane="0" via=":32500275_0_0" dir="s" state="M"/>
    <connection from="151495034" to="-256366919" fromLane="0" toLane="0" via=":21432419_2_0" dir="s" state="M"/>
    <connection from="151495040" to="264308374" fromLane="0" toLane="1" pass="1" via=":32500343_1_0" dir="s" state="M"/>
    <connection from="151495040" to="264308374" fromLane="1" toLane="2" pass="1" via=":32500343_1_1" dir="s" state="M"/>
    <connection from="151495040" to="264308374" fromLane="2" toLane="3" pass="1" via=":32500343_1_2" dir="s" state="M"/>
    <connection from="240042212" to="151495018" fromLane="0" toLane="0" via=":9671124_0_0" dir="R" state="M"/>
    <connection from="240042212" to="151495040" fromLane="1" toLane="0" via=":9671124_1_0" dir="s" state="M"/>
    <connection from="240042212" to="151495040" fromLane="2" toLane="1" via=":9671124_1_1" dir="s" state="M"/>
    <connection from="240042212" to="151495040" fromLane="3" toLane="2" via=":9671124_1_2" dir="s" state="M"/>
    <connection from="24498409" to="4054057" fromLane="0" toLane="0" pass="1" via=":21432413_0_0" dir="s" state="M"/>
    <connection from="256366918" to="24498409" fromLane="0" toLane="0" via=":21432419_0_0" dir="s" state="M"/>
    <connection from="256366918" to="-256366919" fromLane="0" toLane="0" via=":21432419_1_0" dir="t" state="m"/>
    <connection from="264306385" to="264308375" fromLane="0" toLane="0" via=":2699976596_0_0" dir="s" state="M"/>
    <connection from="264306385" to="264308375" fromLane="0" toLane="1" via=":2699976596_0_1" dir="s" state="M"/>
    <connection from="264306385" to="264308375" fromLane="1" toLane="2" via=":2699976596_0_2" dir="s" state="M"/>
    <connection from="264306385" to="264308375" fromLane="2" toLane="3" via=":2699976596_0_3" dir="s" state="M"/>
    <connection from="264308374" to="399250313" fromLane="1" toLane="0" via=":2699976598_0_0" dir="s" state="M"/>
    <connection from="264308374" to="399250313" fromLane="2" toLane="1" via=":2699976598_0_1" dir="s" state="M"/>
    <connection from="264308374" to="399250313" fromLane="3" toLane="2" via=":2699976598_0_2" dir="s" state="M"/>
    <connection from="264308375" to="151495034" fromLane="0" toLane="0" via=":34160979_0_0" dir="s" state="M"/>
    <connection from="264308375" to="264308383" fromLane="1" toLane="0" via=":34160979_1_0" dir="s" state="M"/>
    <connection from="264308375" to="264308383" fromLane="2" toLane="1" via=":34160979_1_1" dir="s" state="M"/>
    <connection from="264308375" to="264308383" fromLane="3" toLane="2" via=":34160979_1_2" dir="s" state="M"/>
    <connection from="264308383" to="4054057" fromLane="0" toLane="1" pass="1" via=":21432413_1_0" dir="s" state="M"/>
    <connection from="264308383" to="4054057" fromLane="1" toLane="2" pass="1" via=":21432413_1_1" dir="s" state="M"/>
    <connection from="264308383" to="4054057" fromLane="2" toLane="3" pass="1" via=":21432413_1_2" dir="s" state="M"/>
    <connection from="290296351" to="240042212" fromLane="0" toLane="0" via=":27474176_0_0" dir="s" state="M"/>
    <connection from="290296351" to="240042212" fromLane="0" toLane="1" via=":27474176_0_1" dir="s" state="M"/>
    <connection from="290296351" to="240042212" fromLane="1" toLane="2" via=":27474176_0_2" dir="s" state="M"/>
    <connection from="290296351" to="240042212" fromLane="2" toLane="3" via=":27474176_0_3" dir="s" state="M"/>
    <connection from="308396220" to="264308374" fromLane="0" toLane="0" pass="1" via=":32500343_0_0" dir="s" state="M"/>
    <connection from="399250313" to="264308373" fromLane="0" toLane="0" via=":2314188136_0_0" dir="s" state="M"/>
    <connection from="399250313" to="264308373" fromLane="1" toLane="1" via=":2314188136_0_1" dir="s" state="M"/>
    <connection from="399250313" to="264308373" fromLane="2" toLane="2" via=":2314188136_0_2" dir="s" state="M"/>
    <connection from="4054057" to="264308376" fromLane="1" toLane="0" via=":2314229789_0_0" dir="s" state="M"/>
    <connection from="4054057" to="264308376" fromLane="2" toLane="1" via=":2314229789_0_1" dir="s" state="M"/>
    <connection from="4054057" to="264308376" fromLane="3" toLane="2" via=":2314229789_0_2" dir="s" state="M"/>

    <connection from=":21432413_0" to="4054057" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from=":21432413_1" to="4054057" fromLane="0" toLane="1" dir="s" state="M"/>
    <connection from=":21432413_1" to="4054057" fromLane="1" toLane="2" dir="s" state="M"/>
    <connection from=":21432413_1" to="4054057" fromLane="2" toLane="3" dir="s" state="M"/>
    <connection from=":21432419_0" to="24498409" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from=":21432419_1" to="-256366919" fromLane="0" toLane="0" via=":21432419_3_0" dir="t" state="m"/>
    <connection from=":21432419_3" to="-256366919" fromLane="0" toLane="0" dir="t" state="M"/>
    <connection from=":21432419_2" to="-256366919" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from=":2314188136_0" to="264308373" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from=":2314188136_0" to="264308373" fromLane="1" toLane="1" dir="s" state="M"/>
    <connection from=":2314188136_0" to="264308373" fromLane="2" toLane="2" dir="s" state="M"/>
    <connection from=":2314229789_0" to="264308376" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from=":2314229789_0" to="264308376" fromLane="1" toLane="1" dir="s" state="M"/>
    <connection from=":2314229789_0" to="264308376" fromLane="2" toLane="2" dir="s" state="M"/>
    <connection from=":2620251425_0" to="256366918" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from=":2620251425_1" to="24498410#0" fromLane="0" toLane="1" via=":2620251425_5_0" dir="t" state="m"/>
    <connection from=":2620251425_5" to="24498410#0" fromLane="0" toLane="1" dir="t" state="M"/>
    <connection from=":2620251425_2" to="24498410#0" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from=":2620251425_2" to="24498410#0" fromLane="1" toLane="1" dir="s" state="M"/>
    <connection from=":2620251425_4" to="256366918" fromLane="0" toLane="0" via=":2620251425_6_0" dir="t" state="m"/>
    <connection from=":2620251425_6" to="256366918" fromLane="0" toLane="0" dir="t" state="M"/>
    <connection from=":2699976596_0" to="264308375" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from=":2699976596_0" to="264308375" fromLane="1" toLane="1" dir="s" state="M"/>
    <connection from=":2699976596_0" to="264308375" fromLane="2" toLane="2" dir="s" state="M"/>
    <connection from=":2699976596_0" to="264308375" fromLane="3" toLane="3" dir="s" state="M"/>
    <connection from=":2699976598_0" to="399250313" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from=":2699976598_0" to="399250313" fromLane="1" toLane="1" dir="s" state="M"/>
    <connection from=":2699976598_0" to="399250313" fromLane="2" toLane="2" dir="s" state="M"/>
    <connection from=":27474176_0" to="240042212" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from=":27474176_0" to="240042212" fromLane="1" toLane="1" dir="s" state="M"/>
    <connection from=":27474176_0" to="240042212" fromLane="2" toLane="2" dir="s" state="M"/>
    <connection from=":27474176_0" to="240042212" fromLane="3" toLane="3" dir="s" state="M"/>
    <connection from=":32500272_0" to="222448597#0" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from=":32500272_0" to="222448597#0" fromLane="1" toLane="1" dir="s" state="M"/>
    <connection from=":32500272_0" to="222448597#0" fromLane="2" toLane="2" dir="s" state="M"/>
    <connection from=":32500275_0" to="308396220" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from=":32500343_0" to="264308374" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from=":32500343_1" to="264308374" fromLane="0" toLane="1" dir="s" state="M"/>
    <connection from=":32500343_1" to="264308374" fromLane="1" toLane="2" dir="s" state="M"/>
    <connection from=":32500343_1" to="264308374" fromLane="2" toLane="3" dir="s" state="M"/>
    <connection from=":34160979_0" to="151495034" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from=":34160979_1" to="264308383" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from=":34160979_1" to="264308383" fromLane="1" toLane="1" dir="s" state="M"/>
    <connection from=":34160979_1" to="264308383" fromLane="2" toLane="2" dir="s" state="M"/>
    <connection from=":9671124_0" to="151495018" fromLane="0" toLane="0" dir="R" state="M"/>
    <connection from=":9671124_1" to="151495040" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from=":9671124_1" to="151495040" fromLane="1" toLane="1" dir="s" state="M"/>
    <connection from=":9671124_1" to="151495040" fromLane="2" toLane="2" dir="s" state="M"/>

</net>
