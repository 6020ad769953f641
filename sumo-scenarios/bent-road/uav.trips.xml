<?xml version="1.0" encoding="UTF-8"?>

<!-- generated on 2026-12-15 21:11:22.108801 by Eclipse SUMO randomTrips.py v1.28.0
<configuration>
    <net-file value="bent.net.xml"/>
    <output-trip-file value="uav.trips.xml"/>
    <prefix value="uav"/>
    <trip-attributes value="type=&quot;uav&quot; departLane=&quot;random&quot; departSpeed=&quot;10&quot;"/>
    <seed value="7"/>
    <validate value="False"/>
    <end value="60.0"/>
    <period value="2.0"/>
</configuration>
-->

<routes xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance" xsi:noNamespaceSchemaLocation="http://sumo.dlr.de/xsd/routes_file.xsd">
    <trip id="uav0" depart="0.00" from="north" to="northeast" type="uav" departLane="random" departSpeed="10"/>
    <trip id="uav1" depart="2.00" from="north" to="northeast" type="uav" departLane="random" departSpeed="10"/>
    <trip id="uav2" depart="4.00" from="north" to="northeast" type="uav" departLane="random" departSpeed="10"/>
    <trip id="uav3" depart="6.00" from="north" to="northeast" type="uav" departLane="random" departSpeed="10"/>
    <trip id="uav4" depart="8.00" from="north" to="northeast" type="uav" departLane="random" departSpeed="10"/>
    <trip id="uav5" depart="10.00" from="north" to="northeast" type="uav" departLane="random" departSpeed="10"/>
    <trip id="uav6" depart="12.00" from="north" to="northeast" type="uav" departLane="random" departSpeed="10"/>
    <trip id="uav7" depart="14.00" from="north" to="northeast" type="uav" departLane="random" departSpeed="10"/>
    <trip id="uav8" depart="16.00" from="north" to="northeast" type="uav" departLane="random" departSpeed="10"/>
    <trip id="uav9" depart="18.00" from="north" to="northeast" type="uav" departLane="random" departSpeed="10"/>
    <trip id="uav10" depart="20.00" from="north" to="northeast" type="uav" departLane="random" departSpeed="10"/>
    <trip id="uav11" depart="22.00" from="north" to="northeast" type="uav" departLane="random" departSpeed="10"/>
    <trip id="uav12" depart="24.00" from="north" to="northeast" type="uav" departLane="random" departSpeed="10"/>
    <trip id="uav13" depart="26.00" from="north" to="northeast" type="uav" departLane="random" departSpeed="10"/>
    <trip id="uav14" depart="28.00" from="north" to="northeast" type="uav" departLane="random" departSpeed="10"/>
    <trip id="uav15" depart="30.00" from="north" to="northeast" type="uav" departLane="random" departSpeed="10"/>
    <trip id="uav16" depart="32.00" from="north" to="northeast" type="uav" departLane="random" departSpeed="10"/>
    <trip id="uav17" depart="34.00" from="north" to="northeast" type="uav" departLane="random" departSpeed="10"/>
    <trip id="uav18" depart="36.00" from="north" to="northeast" type="uav" departLane="random" departSpeed="10"/>
    <trip id="uav19" depart="38.00" from="north" to="northeast" type="uav" departLane="random" departSpeed="10"/>
    <trip id="uav20" depart="40.00" from="north" to="northeast" type="uav" departLane="random" departSpeed="10"/>
    <trip id="uav21" depart="42.00" from="north" to="northeast" type="uav" departLane="random" departSpeed="10"/>
    <trip id="uav22" depart="44.00" from="north" to="northeast" type="uav" departLane="random" departSpeed="10"/>
    <trip id="uav23" depart="46.00" from="north" to="northeast" type="uav" departLane="random" departSpeed="10"/>
    <trip id="uav24" depart="48.00" from="north" to="northeast" type="uav" departLane="random" departSpeed="10"/>
    <trip id="uav25" depart="50.00" from="north" to="northeast" type="uav" departLane="random" departSpeed="10"/>
    <trip id="uav26" depart="52.00" from="north" to="northeast" type="uav" departLane="random" departSpeed="10"/>
    <trip id="uav27" depart="54.00" from="north" to="northeast" type="uav" departLane="random" departSpeed="10"/>
    <trip id="uav28" depart="56.00" from="north" to="northeast" type="uav" departLane="random" departSpeed="10"/>
    <trip id="uav29" depart="58.00" from="north" to="northeast" type="uav" departLane="random" departSpeed="10"/>
</routes>
