<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription
  fmiVersion="3.0"
  modelName="Selector"
  instantiationToken="{6b7f3c1e-2d4a-4b8e-9f10-7a5c2e9d0003}"
  description="A gear selector: y = x in Drive, -x in Reverse, 0 in Neutral; fails on purpose at fail_at"
  generationTool="fmi_adapter fmu_sdk"
  variableNamingConvention="structured">
  <CoSimulation
    modelIdentifier="Selector"
    canHandleVariableCommunicationStepSize="true"
    canGetAndSetFMUState="true"
    canSerializeFMUState="true"/>
  <UnitDefinitions>
    <Unit name="s"><BaseUnit s="1"/></Unit>
  </UnitDefinitions>
  <TypeDefinitions>
    <EnumerationType name="Gear">
      <Item name="Reverse" value="1"/>
      <Item name="Neutral" value="2"/>
      <Item name="Drive" value="3"/>
    </EnumerationType>
  </TypeDefinitions>
  <DefaultExperiment startTime="0" stopTime="10" stepSize="0.01"/>
  <ModelVariables>
    <Float64 name="time" valueReference="999" causality="independent" variability="continuous" unit="s" description="simulation time"/>
    <Float64 name="x" valueReference="0" causality="input" variability="continuous" start="0" description="input signal"/>
    <Float64 name="y" valueReference="1" causality="output" variability="continuous" description="x, -x or 0 by the gear"/>
    <Float64 name="fail_at" valueReference="2" causality="parameter" variability="fixed" start="1e300" unit="s" description="the step at or after this time fails"/>
    <Enumeration name="gear" declaredType="Gear" valueReference="1000" causality="input" variability="discrete" start="2" description="the gear"/>
    <Enumeration name="gear_out" declaredType="Gear" valueReference="1001" causality="output" variability="discrete" description="the gear, echoed"/>
    <Boolean name="in_drive" valueReference="2000" causality="output" variability="discrete" description="the gear is Drive"/>
  </ModelVariables>
  <ModelStructure>
    <Output valueReference="1" dependencies="0 1000"/>
    <Output valueReference="1001" dependencies="1000"/>
    <Output valueReference="2000" dependencies="1000"/>
    <InitialUnknown valueReference="1"/>
    <InitialUnknown valueReference="1001"/>
    <InitialUnknown valueReference="2000"/>
  </ModelStructure>
</fmiModelDescription>
