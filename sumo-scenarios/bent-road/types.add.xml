<additional>
    <vType id="uav" vClass="passenger" length="2" minGap="5" maxSpeed="20" color="0,160,255"/>
    <vType id="car" vClass="passenger" length="2" minGap="5" maxSpeed="15"/>
</additional>
