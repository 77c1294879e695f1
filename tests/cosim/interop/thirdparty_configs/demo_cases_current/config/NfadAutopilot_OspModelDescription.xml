<?xml version="1.0" encoding="utf-8" ?>
<OspModelDescription xmlns="https://open-simulation-platform.com/OspModelDescription/1.0.1" version="1.0">
    <VariableGroups>
        <Generic name="measurements">
            <Variable ref="heading_measured"/>
            <Variable ref="yaw_rate"/>
        </Generic>
    </VariableGroups>
</OspModelDescription>
