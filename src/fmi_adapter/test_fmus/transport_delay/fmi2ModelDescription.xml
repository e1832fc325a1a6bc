<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription
  fmiVersion="2.0"
  modelName="TransportDelay"
  guid="{6b7f3c1e-2d4a-4b8e-9f10-7a5c2e9d0001}"
  description="Transport delay y(t) = x(t - d), linear between input samples"
  generationTool="fmi_adapter fmu_sdk"
  variableNamingConvention="structured"
  numberOfEventIndicators="0">
  <CoSimulation
    modelIdentifier="TransportDelay"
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
  <DefaultExperiment startTime="0" stopTime="10" stepSize="0.001"/>
  <ModelVariables>
    <!-- 1 --><ScalarVariable name="x" valueReference="0" causality="input" variability="continuous" description="input signal">
      <Real start="0"/>
    </ScalarVariable>
    <!-- 2 --><ScalarVariable name="y" valueReference="1" causality="output" variability="continuous" initial="calculated" description="delayed input x(t - d)">
      <Real/>
    </ScalarVariable>
    <!-- 3 --><ScalarVariable name="d" valueReference="2" causality="parameter" variability="fixed" initial="exact" description="delay">
      <Real start="1" unit="s" min="0"/>
    </ScalarVariable>
    <!-- 4 --><ScalarVariable name="steps" valueReference="1000" causality="output" variability="discrete" initial="calculated" description="number of doStep calls">
      <Integer/>
    </ScalarVariable>
    <!-- 5 --><ScalarVariable name="bypass" valueReference="2000" causality="input" variability="discrete" description="pass the input through undelayed">
      <Boolean start="false"/>
    </ScalarVariable>
  </ModelVariables>
  <ModelStructure>
    <Outputs>
      <Unknown index="2" dependencies="1 5"/>
      <Unknown index="4" dependencies=""/>
    </Outputs>
    <InitialUnknowns>
      <Unknown index="2"/>
      <Unknown index="4"/>
    </InitialUnknowns>
  </ModelStructure>
</fmiModelDescription>
