<?xml version="1.0" encoding="utf-8" ?>
<OspModelDescription xmlns="https://open-simulation-platform.com/OspModelDescription/1.0.1" version="1.0">
    <UnitDefinitions>
        <Unit name="m/s">
            <BaseUnit kg="0" m="1" s="-1" A="0" K="0" mol="0" cd="0" rad="0" factor="1.0" offset="0.0"/>
        </Unit>
        <Unit name="rad">
            <BaseUnit kg="0" m="0" s="0" A="0" K="0" mol="0" cd="0" rad="1" factor="1.0" offset="0.0"/>
        </Unit>
    </UnitDefinitions>
    <VariableGroups>
        <!-- OUTPUTS -->
        <Generic name="rudder_and_heading_disturbance">
            <AngularDisplacement name="disturbance_rudder_group">
                <Variable ref="disturbance_rudder" unit="rad"/>
            </AngularDisplacement>
            <AngularDisplacement name="heading_disturbance_group">
                <Variable ref="heading_disturbance" unit="rad"/>
            </AngularDisplacement>
        </Generic>
        <LinearVelocity name="current_velocity">
            <Variable ref="current_velocity_north" unit="m/s" axis="x"/>
            <Variable ref="current_velocity_east" unit="m/s" axis="y"/>
        </LinearVelocity>
    </VariableGroups>
</OspModelDescription>
