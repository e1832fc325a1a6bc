<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription
  fmiVersion="3.0"
  modelName="Terminating"
  instantiationToken="{6b7f3c1e-2d4a-4b8e-9f10-7a5c2e9d0004}"
  description="Asks the importer to end the simulation at t_end; y = u until then"
  generationTool="fmi_adapter fmu_sdk"
  variableNamingConvention="structured">
  <CoSimulation
    modelIdentifier="Terminating"
    canHandleVariableCommunicationStepSize="true"
    canGetAndSetFMUState="true"
    canSerializeFMUState="true"
    canReturnEarlyAfterIntermediateUpdate="false"/>
  <UnitDefinitions>
    <Unit name="s"><BaseUnit s="1"/></Unit>
  </UnitDefinitions>
  <DefaultExperiment startTime="0" stepSize="0.001"/>
  <ModelVariables>
    <Float64 name="time" valueReference="999" causality="independent" variability="continuous" unit="s" description="simulation time"/>
    <Float64 name="u" valueReference="0" causality="input" variability="continuous" start="0" description="input signal"/>
    <Float64 name="y" valueReference="1" causality="output" variability="continuous" description="the input u"/>
    <Float64 name="t_end" valueReference="2" causality="parameter" variability="fixed" start="1" unit="s" description="the time at which the model asks to end the simulation"/>
    <Float64 name="elapsed" valueReference="3" causality="output" variability="continuous" unit="s" description="time since the start"/>
    <Int32 name="steps" valueReference="1000" causality="output" variability="discrete" description="number of doStep calls"/>
  </ModelVariables>
  <ModelStructure>
    <Output valueReference="1" dependencies="0"/>
    <Output valueReference="3" dependencies=""/>
    <Output valueReference="1000" dependencies=""/>
    <InitialUnknown valueReference="1"/>
    <InitialUnknown valueReference="3"/>
    <InitialUnknown valueReference="1000"/>
  </ModelStructure>
</fmiModelDescription>
