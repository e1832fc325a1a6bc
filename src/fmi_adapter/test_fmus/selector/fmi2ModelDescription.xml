<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription
  fmiVersion="2.0"
  modelName="Selector"
  guid="{6b7f3c1e-2d4a-4b8e-9f10-7a5c2e9d0003}"
  description="A gear selector: y = x in Drive, -x in Reverse, 0 in Neutral; fails on purpose at fail_at"
  generationTool="fmi_adapter fmu_sdk"
  variableNamingConvention="structured"
  numberOfEventIndicators="0">
  <CoSimulation
    modelIdentifier="Selector"
    canHandleVariableCommunicationStepSize="true"
    canGetAndSetFMUstate="true"
    canSerializeFMUstate="true">
    <SourceFiles>
      <File name="instance.c"/>
      <File name="fmi2_wrapper.c"/>
      <File name="model.c"/>
    </SourceFiles>
  </CoSimulation>
  <UnitDefinitions>
    <Unit name="s"><BaseUnit s="1"/></Unit>
  </UnitDefinitions>
  <TypeDefinitions>
    <SimpleType name="Gear">
      <Enumeration>
        <Item name="Reverse" value="1"/>
        <Item name="Neutral" value="2"/>
        <Item name="Drive" value="3"/>
      </Enumeration>
    </SimpleType>
  </TypeDefinitions>
  <DefaultExperiment startTime="0" stopTime="10" stepSize="0.01"/>
  <ModelVariables>
    <!-- 1 --><ScalarVariable name="x" valueReference="0" causality="input" variability="continuous" description="input signal">
      <Real start="0"/>
    </ScalarVariable>
    <!-- 2 --><ScalarVariable name="y" valueReference="1" causality="output" variability="continuous" initial="calculated" description="x, -x or 0 by the gear">
      <Real/>
    </ScalarVariable>
    <!-- 3 --><ScalarVariable name="fail_at" valueReference="2" causality="parameter" variability="fixed" initial="exact" description="the step at or after this time fails">
      <Real start="1e300" unit="s"/>
    </ScalarVariable>
    <!-- 4 --><ScalarVariable name="gear" valueReference="1000" causality="input" variability="discrete" description="the gear">
      <Enumeration declaredType="Gear" start="2"/>
    </ScalarVariable>
    <!-- 5 --><ScalarVariable name="gear_out" valueReference="1001" causality="output" variability="discrete" initial="calculated" description="the gear, echoed">
      <Enumeration declaredType="Gear"/>
    </ScalarVariable>
    <!-- 6 --><ScalarVariable name="in_drive" valueReference="2000" causality="output" variability="discrete" initial="calculated" description="the gear is Drive">
      <Boolean/>
    </ScalarVariable>
  </ModelVariables>
  <ModelStructure>
    <Outputs>
      <Unknown index="2" dependencies="1 4"/>
      <Unknown index="5" dependencies="4"/>
      <Unknown index="6" dependencies="4"/>
    </Outputs>
    <InitialUnknowns>
      <Unknown index="2"/>
      <Unknown index="5"/>
      <Unknown index="6"/>
    </InitialUnknowns>
  </ModelStructure>
</fmiModelDescription>
