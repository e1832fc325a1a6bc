<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription
  fmiVersion="3.0"
  modelName="TransportDelay"
  instantiationToken="{6b7f3c1e-2d4a-4b8e-9f10-7a5c2e9d0001}"
  description="Transport delay y(t) = x(t - d), linear between input samples"
  generationTool="fmi_adapter fmu_sdk"
  variableNamingConvention="structured">
  <CoSimulation
    modelIdentifier="TransportDelay"
    canHandleVariableCommunicationStepSize="true"
    canGetAndSetFMUState="true"
    canSerializeFMUState="true"/>
  <UnitDefinitions>
    <Unit name="s"><BaseUnit s="1"/></Unit>
  </UnitDefinitions>
  <DefaultExperiment startTime="0" stopTime="10" stepSize="0.001"/>
  <ModelVariables>
    <Float64 name="time" valueReference="999" causality="independent" variability="continuous" unit="s" description="simulation time"/>
    <Float64 name="x" valueReference="0" causality="input" variability="continuous" start="0" description="input signal"/>
    <Float64 name="y" valueReference="1" causality="output" variability="continuous" description="delayed input x(t - d)"/>
    <Float64 name="d" valueReference="2" causality="parameter" variability="fixed" start="1" unit="s" min="0" description="delay"/>
    <Int32 name="steps" valueReference="1000" causality="output" variability="discrete" description="number of doStep calls"/>
    <Boolean name="bypass" valueReference="2000" causality="input" variability="discrete" start="false" description="pass the input through undelayed"/>
  </ModelVariables>
  <ModelStructure>
    <Output valueReference="1" dependencies="0 2000"/>
    <Output valueReference="1000" dependencies=""/>
    <InitialUnknown valueReference="1"/>
    <InitialUnknown valueReference="1000"/>
  </ModelStructure>
</fmiModelDescription>
