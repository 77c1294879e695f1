<?xml version="1.0" encoding="utf-8" ?>
<!-- In the form of open-simulation-platform/demo-cases (construction-vessel, gunnerus-dp):
     the configuration in config/, the FMUs in ../fmus/, the OspModelDescriptions beside the
     configuration, variable groups connected as groups, no EndTime (the caller gives the
     stop time), InitialValues of all four types (libcosim test data: Boolean as "1"),
     causality attributes on the variables (libcosim's quarter_truck). -->
<OspSystemStructure
        xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance"
        xsi:schemaLocation="http://opensimulationplatform.com/MSMI/OSPSystemStructure ../../../src/cpp/xsd/OspSystemStructure.xsd"
        xmlns="http://opensimulationplatform.com/MSMI/OSPSystemStructure"
        version="0.1">
    <StartTime>0.0</StartTime>
    <BaseStepSize>0.1</BaseStepSize>
    <Algorithm>fixedStep</Algorithm>
    <Simulators>
        <Simulator name="disturbances" source="../fmus/Disturbances.fmu" stepSize="0.1">
            <InitialValues>
                <InitialValue variable="current_speed">
                    <Real value="1.0"/>
                </InitialValue>
                <InitialValue variable="current_direction">
                    <Real value="1"/>
                </InitialValue>
                <InitialValue variable="sea_state">
                    <Integer value="4"/>
                </InitialValue>
                <InitialValue variable="current_moment_in_rudder">
                    <Boolean value="1"/>
                </InitialValue>
            </InitialValues>
        </Simulator>
        <Simulator name="ship" source="../fmus/ShipPlant.fmu">
            <InitialValues/>
        </Simulator>
        <Simulator name="autopilot" source="../fmus/NfadAutopilot.fmu" stepSize="0.1">
            <InitialValues>
                <InitialValue variable="mode">
                    <String value="nfad"/>
                </InitialValue>
                <InitialValue variable="steering_step">
                    <Real value="8"/>
                </InitialValue>
                <InitialValue variable="heading_setpoint">
                    <Real value="0.8726646259971648"/>
                </InitialValue>
            </InitialValues>
        </Simulator>
    </Simulators>

    <Connections>
        <VariableGroupConnection>
            <VariableGroup simulator="disturbances" name="current_velocity"/>
            <VariableGroup simulator="ship" name="current_velocity"/>
        </VariableGroupConnection>

        <VariableGroupConnection>
            <!-- the input group first: the direction comes from the causalities -->
            <VariableGroup simulator="ship" name="disturbance_inputs"/>
            <VariableGroup simulator="disturbances" name="rudder_and_heading_disturbance"/>
        </VariableGroupConnection>

        <VariableGroupConnection>
            <VariableGroup simulator="ship" name="heading_feedback"/>
            <VariableGroup simulator="autopilot" name="measurements"/>
        </VariableGroupConnection>

        <VariableConnection>
            <Variable simulator="ship" name="rudder_order" causality="input"/>
            <Variable simulator="autopilot" name="rudder_order" causality="output"/>
        </VariableConnection>

        <VariableConnection>
            <Variable simulator="ship" name="heading" causality="output"/>
            <Variable simulator="disturbances" name="heading" causality="input"/>
        </VariableConnection>
    </Connections>
</OspSystemStructure>
