<nodes>
    <node id="s" x="0" y="0"/>
    <node id="m" x="0" y="1500"/>
    <node id="e" x="1273" y="2773"/>
</nodes>
