<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription
  fmiVersion="2.0"
  modelName="Terminating"
  guid="{6b7f3c1e-2d4a-4b8e-9f10-7a5c2e9d0004}"
  description="Asks the importer to end the simulation at t_end; y = u until then"
  generationTool="fmi_adapter fmu_sdk"
  variableNamingConvention="structured"
  numberOfEventIndicators="0">
  <CoSimulation
    modelIdentifier="Terminating"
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
  <DefaultExperiment startTime="0" stepSize="0.001"/>
  <ModelVariables>
    <!-- 1 --><ScalarVariable name="u" valueReference="0" causality="input" variability="continuous" description="input signal">
      <Real start="0"/>
    </ScalarVariable>
    <!-- 2 --><ScalarVariable name="y" valueReference="1" causality="output" variability="continuous" initial="calculated" description="the input u">
      <Real/>
    </ScalarVariable>
    <!-- 3 --><ScalarVariable name="t_end" valueReference="2" causality="parameter" variability="fixed" initial="exact" description="the time at which the model asks to end the simulation">
      <Real start="1" unit="s"/>
    </ScalarVariable>
    <!-- 4 --><ScalarVariable name="elapsed" valueReference="3" causality="output" variability="continuous" initial="calculated" description="time since the start">
      <Real unit="s"/>
    </ScalarVariable>
    <!-- 5 --><ScalarVariable name="steps" valueReference="1000" causality="output" variability="discrete" initial="calculated" description="number of doStep calls">
      <Integer/>
    </ScalarVariable>
  </ModelVariables>
  <ModelStructure>
    <Outputs>
      <Unknown index="2" dependencies="1"/>
      <Unknown index="4" dependencies=""/>
      <Unknown index="5" dependencies=""/>
    </Outputs>
    <InitialUnknowns>
      <Unknown index="2"/>
      <Unknown index="4"/>
      <Unknown index="5"/>
    </InitialUnknowns>
  </ModelStructure>
</fmiModelDescription>
