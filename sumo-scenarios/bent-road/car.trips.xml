<?xml version="1.0" encoding="UTF-8"?>

<!-- generated on 2026-12-15 21:11:22.274778 by Eclipse SUMO randomTrips.py v1.28.0
<configuration>
    <net-file value="bent.net.xml"/>
    <output-trip-file value="car.trips.xml"/>
    <prefix value="car"/>
    <trip-attributes value="type=&quot;car&quot; departLane=&quot;random&quot; departSpeed=&quot;10&quot;"/>
    <seed value="7"/>
    <validate value="False"/>
    <end value="60.0"/>
    <period value="5.0"/>
</configuration>
-->

<routes xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance" xsi:noNamespaceSchemaLocation="http://sumo.dlr.de/xsd/routes_file.xsd">
    <trip id="car0" depart="0.00" from="north" to="northeast" type="car" departLane="random" departSpeed="10"/>
    <trip id="car1" depart="5.00" from="north" to="northeast" type="car" departLane="random" departSpeed="10"/>
    <trip id="car2" depart="10.00" from="north" to="northeast" type="car" departLane="random" departSpeed="10"/>
    <trip id="car3" depart="15.00" from="north" to="northeast" type="car" departLane="random" departSpeed="10"/>
    <trip id="car4" depart="20.00" from="north" to="northeast" type="car" departLane="random" departSpeed="10"/>
    <trip id="car5" depart="25.00" from="north" to="northeast" type="car" departLane="random" departSpeed="10"/>
    <trip id="car6" depart="30.00" from="north" to="northeast" type="car" departLane="random" departSpeed="10"/>
    <trip id="car7" depart="35.00" from="north" to="northeast" type="car" departLane="random" departSpeed="10"/>
    <trip id="car8" depart="40.00" from="north" to="northeast" type="car" departLane="random" departSpeed="10"/>
    <trip id="car9" depart="45.00" from="north" to="northeast" type="car" departLane="random" departSpeed="10"/>
    <trip id="car10" depart="50.00" from="north" to="northeast" type="car" departLane="random" departSpeed="10"/>
    <trip id="car11" depart="55.00" from="north" to="northeast" type="car" departLane="random" departSpeed="10"/>
</routes>
