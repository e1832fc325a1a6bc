<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription
  fmiVersion="2.0"
  modelName="DampedPendulum"
  guid="{6b7f3c1e-2d4a-4b8e-9f10-7a5c2e9d0002}"
  description="Damped pendulum m l^2 theta'' = -m g l sin(theta) - c theta' + tau"
  generationTool="fmi_adapter fmu_sdk"
  variableNamingConvention="structured"
  numberOfEventIndicators="0">
  <ModelExchange
    modelIdentifier="DampedPendulum"
    canGetAndSetFMUstate="true"
    canSerializeFMUstate="true">
    <SourceFiles>
      <File name="instance.c"/>
      <File name="fmi2_wrapper.c"/>
      <File name="model.c"/>
    </SourceFiles>
  </ModelExchange>
  <CoSimulation
    modelIdentifier="DampedPendulum"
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
    <!-- 1 --><ScalarVariable name="theta" valueReference="0" causality="output" variability="continuous" initial="calculated" description="angle from the downward vertical">
      <Real unit="rad"/>
    </ScalarVariable>
    <!-- 2 --><ScalarVariable name="omega" valueReference="1" causality="output" variability="continuous" initial="calculated" description="angular velocity">
      <Real unit="rad/s"/>
    </ScalarVariable>
    <!-- 3 --><ScalarVariable name="tau" valueReference="2" causality="input" variability="continuous" description="external torque">
      <Real start="0" unit="N.m"/>
    </ScalarVariable>
    <!-- 4 --><ScalarVariable name="l" valueReference="3" causality="parameter" variability="fixed" initial="exact" description="length">
      <Real start="1" unit="m"/>
    </ScalarVariable>
    <!-- 5 --><ScalarVariable name="m" valueReference="4" causality="parameter" variability="fixed" initial="exact" description="mass">
      <Real start="1" unit="kg"/>
    </ScalarVariable>
    <!-- 6 --><ScalarVariable name="g" valueReference="5" causality="parameter" variability="fixed" initial="exact" description="gravity">
      <Real start="9.81" unit="m/s2"/>
    </ScalarVariable>
    <!-- 7 --><ScalarVariable name="c" valueReference="6" causality="parameter" variability="fixed" initial="exact" description="viscous damping">
      <Real start="0.5" unit="N.m.s/rad"/>
    </ScalarVariable>
    <!-- 8 --><ScalarVariable name="theta_start" valueReference="7" causality="parameter" variability="fixed" initial="exact" description="initial angle">
      <Real start="0.5" unit="rad"/>
    </ScalarVariable>
    <!-- 9 --><ScalarVariable name="omega_start" valueReference="8" causality="parameter" variability="fixed" initial="exact" description="initial angular velocity">
      <Real start="0" unit="rad/s"/>
    </ScalarVariable>
    <!-- 10 --><ScalarVariable name="h_int" valueReference="9" causality="parameter" variability="fixed" initial="exact" description="internal Runge-Kutta step in co-simulation">
      <Real start="0.001" unit="s"/>
    </ScalarVariable>
    <!-- 11 --><ScalarVariable name="der(theta)" valueReference="10" causality="local" variability="continuous" initial="calculated">
      <Real unit="rad/s" derivative="1"/>
    </ScalarVariable>
    <!-- 12 --><ScalarVariable name="der(omega)" valueReference="11" causality="local" variability="continuous" initial="calculated">
      <Real unit="rad/s2" derivative="2"/>
    </ScalarVariable>
  </ModelVariables>
  <ModelStructure>
    <Outputs>
      <Unknown index="1" dependencies="1"/>
      <Unknown index="2" dependencies="2"/>
    </Outputs>
    <Derivatives>
      <Unknown index="11" dependencies="2"/>
      <Unknown index="12" dependencies="1 2 3"/>
    </Derivatives>
    <InitialUnknowns>
      <Unknown index="1"/>
      <Unknown index="2"/>
      <Unknown index="11"/>
      <Unknown index="12"/>
    </InitialUnknowns>
  </ModelStructure>
</fmiModelDescription>
