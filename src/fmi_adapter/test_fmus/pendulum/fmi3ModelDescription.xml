<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription
  fmiVersion="3.0"
  modelName="DampedPendulum"
  instantiationToken="{6b7f3c1e-2d4a-4b8e-9f10-7a5c2e9d0002}"
  description="Damped pendulum m l^2 theta'' = -m g l sin(theta) - c theta' + tau"
  generationTool="fmi_adapter fmu_sdk"
  variableNamingConvention="structured">
  <ModelExchange
    modelIdentifier="DampedPendulum"
    canGetAndSetFMUState="true"
    canSerializeFMUState="true"/>
  <CoSimulation
    modelIdentifier="DampedPendulum"
    canHandleVariableCommunicationStepSize="true"
    canGetAndSetFMUState="true"
    canSerializeFMUState="true"/>
  <UnitDefinitions>
    <Unit name="rad"/>
    <Unit name="rad/s"><BaseUnit s="-1"/></Unit>
    <Unit name="rad/s2"><BaseUnit s="-2"/></Unit>
    <Unit name="m"><BaseUnit m="1"/></Unit>
    <Unit name="kg"><BaseUnit kg="1"/></Unit>
    <Unit name="s"><BaseUnit s="1"/></Unit>
    <Unit name="m/s2"><BaseUnit m="1" s="-2"/></Unit>
    <Unit name="N.m"><BaseUnit kg="1" m="2" s="-2"/></Unit>
    <Unit name="N.m.s/rad"><BaseUnit kg="1" m="2" s="-1"/></Unit>
  </UnitDefinitions>
  <DefaultExperiment startTime="0" stopTime="10" stepSize="0.01"/>
  <ModelVariables>
    <Float64 name="time" valueReference="999" causality="independent" variability="continuous" unit="s" description="simulation time"/>
    <Float64 name="theta" valueReference="0" causality="output" variability="continuous" initial="calculated" unit="rad" description="angle from the downward vertical"/>
    <Float64 name="omega" valueReference="1" causality="output" variability="continuous" initial="calculated" unit="rad/s" description="angular velocity"/>
    <Float64 name="tau" valueReference="2" causality="input" variability="continuous" start="0" unit="N.m" description="external torque"/>
    <Float64 name="l" valueReference="3" causality="parameter" variability="fixed" start="1" unit="m" description="length"/>
    <Float64 name="m" valueReference="4" causality="parameter" variability="fixed" start="1" unit="kg" description="mass"/>
    <Float64 name="g" valueReference="5" causality="parameter" variability="fixed" start="9.81" unit="m/s2" description="gravity"/>
    <Float64 name="c" valueReference="6" causality="parameter" variability="fixed" start="0.5" unit="N.m.s/rad" description="viscous damping"/>
    <Float64 name="theta_start" valueReference="7" causality="parameter" variability="fixed" start="0.5" unit="rad" description="initial angle"/>
    <Float64 name="omega_start" valueReference="8" causality="parameter" variability="fixed" start="0" unit="rad/s" description="initial angular velocity"/>
    <Float64 name="h_int" valueReference="9" causality="parameter" variability="fixed" start="0.001" unit="s" description="internal Runge-Kutta step in co-simulation"/>
    <Float64 name="der(theta)" valueReference="10" causality="local" variability="continuous" unit="rad/s" derivative="0"/>
    <Float64 name="der(omega)" valueReference="11" causality="local" variability="continuous" unit="rad/s2" derivative="1"/>
  </ModelVariables>
  <ModelStructure>
    <Output valueReference="0"/>
    <Output valueReference="1"/>
    <ContinuousStateDerivative valueReference="10"/>
    <ContinuousStateDerivative valueReference="11"/>
    <InitialUnknown valueReference="0"/>
    <InitialUnknown valueReference="1"/>
    <InitialUnknown valueReference="10"/>
    <InitialUnknown valueReference="11"/>
  </ModelStructure>
</fmiModelDescription>
