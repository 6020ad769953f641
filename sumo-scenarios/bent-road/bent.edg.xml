<edges>
    <edge id="north" from="s" to="m" numLanes="4" speed="20"/>
    <edge id="northeast" from="m" to="e" numLanes="3" speed="20"/>
</edges>
