<?xml version="1.0" encoding="UTF-8"?>
<!-- The interface the C++ fmi_adapter's tests rely on: x, y and d in this
     order, d = 2 s, a default step of 1 ms, a fixed communication step. -->
<fmiModelDescription
  fmiVersion="2.0"
  modelName="TransportDelay"
  guid="{6b7f3c1e-2d4a-4b8e-9f10-7a5c2e9d0c99}"
  description="Transport delay y(t) = x(t - d), as the C++ fmi_adapter's tests use it"
  generationTool="fmi_adapter fmu_sdk"
  variableNamingConvention="flat"
  numberOfEventIndicators="0">
  <CoSimulation
    modelIdentifier="TransportDelay"
    canHandleVariableCommunicationStepSize="false">
    <SourceFiles>
      <File name="instance.c"/>
      <File name="fmi2_wrapper.c"/>
      <File name="model.c"/>
    </SourceFiles>
  </CoSimulation>
  <DefaultExperiment stepSize="0.001"/>
  <ModelVariables>
    <!-- 1 --><ScalarVariable name="x" valueReference="0" causality="input" variability="continuous">
      <Real start="0"/>
    </ScalarVariable>
    <!-- 2 --><ScalarVariable name="y" valueReference="1" causality="output" variability="continuous" initial="calculated">
      <Real/>
    </ScalarVariable>
    <!-- 3 --><ScalarVariable name="d" valueReference="2" causality="parameter" variability="fixed" initial="exact">
      <Real start="2.0"/>
    </ScalarVariable>
  </ModelVariables>
  <ModelStructure>
    <Outputs>
      <Unknown index="2" dependencies="1"/>
    </Outputs>
    <InitialUnknowns>
      <Unknown index="2"/>
    </InitialUnknowns>
  </ModelStructure>
</fmiModelDescription>
