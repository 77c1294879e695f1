<?xml version="1.0" encoding="utf-8" ?>
<!-- In the form of libcosim's test data (tests/data/msmi/OspSystemStructure_EndTime.xml):
     EndTime, Functions/LinearTransformation with SignalConnections (here: the radian to
     degree conversions), VariableConnections and SignalConnections interleaved, no
     OspModelDescriptions. -->
<OspSystemStructure
        xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance"
        xsi:schemaLocation="http://opensimulationplatform.com/MSMI/OSPSystemStructure ../../../data/xsd/OspSystemStructure.xsd"
        xmlns="http://opensimulationplatform.com/MSMI/OSPSystemStructure"
        version="0.1">
    <StartTime>0.0</StartTime>
    <EndTime>300.0</EndTime>
    <BaseStepSize>0.1</BaseStepSize>
    <Algorithm>fixedStep</Algorithm>
    <Simulators>
        <Simulator name="ship" source="LinearNomotoShip.fmu"/>
        <Simulator name="autopilot" source="PlainPidAutopilot.fmu" stepSize="0.1">
            <InitialValues>
                <InitialValue variable="limit_deg">
                    <Real value="35"/>
                </InitialValue>
                <InitialValue variable="sample_period">
                    <Real value="8.0"/>
                </InitialValue>
                <InitialValue variable="course_ref_deg">
                    <Real value="50"/>
                </InitialValue>
            </InitialValues>
        </Simulator>
        <Simulator name="disturbances" source="Disturbances.fmu"/>
    </Simulators>
    <Functions>
        <LinearTransformation name="rudderDisturbanceToDeg" factor="57.29577951308232" offset="0.0"/>
        <LinearTransformation name="headingNoiseToDeg" factor="57.29577951308232" offset="0"/>
        <LinearTransformation name="headingToRad" factor="0.017453292519943295" offset="0"/>
    </Functions>
    <Connections>
        <SignalConnection>
            <Variable simulator="disturbances" name="disturbance_rudder"/>
            <Signal function="rudderDisturbanceToDeg" name="in"/>
        </SignalConnection>

        <VariableConnection>
            <Variable simulator="autopilot" name="rudder_cmd_deg"/>
            <Variable simulator="ship" name="delta_cmd_deg"/>
        </VariableConnection>

        <SignalConnection>
            <Signal function="rudderDisturbanceToDeg" name="out"/>
            <Variable simulator="ship" name="delta_dist_deg"/>
        </SignalConnection>
        <SignalConnection>
            <Variable simulator="disturbances" name="heading_disturbance"/>
            <Signal function="headingNoiseToDeg" name="in"/>
        </SignalConnection>
        <SignalConnection>
            <Signal function="headingNoiseToDeg" name="out"/>
            <Variable simulator="ship" name="psi_noise_deg"/>
        </SignalConnection>

        <VariableConnection>
            <Variable simulator="ship" name="psi_meas_deg"/>
            <Variable simulator="autopilot" name="course_meas_deg"/>
        </VariableConnection>

        <SignalConnection>
            <Variable simulator="ship" name="psi_deg"/>
            <Signal function="headingToRad" name="in"/>
        </SignalConnection>
        <SignalConnection>
            <Signal function="headingToRad" name="out"/>
            <Variable simulator="disturbances" name="heading"/>
        </SignalConnection>
    </Connections>
</OspSystemStructure>
