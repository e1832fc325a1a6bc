<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription
  fmiVersion="2.0"
  modelName="PathFilter"
  guid="{0c7b5f0e-8a43-4a4f-b6a1-3d2f1e9c7a10}"
  description="Caster-aware feed-forward Path Filter of the ActiveShuttle (Schroeder, Lenord, Lange 2019, eqs. 10-12)"
  generationTool="fmi_adapter fmu_sdk"
  variableNamingConvention="flat"
  numberOfEventIndicators="0">
  <CoSimulation
    modelIdentifier="PathFilter"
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
    <Unit name="m"><BaseUnit m="1"/></Unit>
    <Unit name="s"><BaseUnit s="1"/></Unit>
    <Unit name="m/s"><BaseUnit m="1" s="-1"/></Unit>
    <Unit name="rad"/>
    <Unit name="rad/s"><BaseUnit s="-1"/></Unit>
  </UnitDefinitions>
  <DefaultExperiment startTime="0" stepSize="0.001"/>
  <ModelVariables>
    <!-- 1 --><ScalarVariable name="v_des" valueReference="0" causality="input" variability="continuous" description="desired longitudinal velocity v (twist.linear.x of /velDes)">
      <Real start="0" unit="m/s"/></ScalarVariable>
    <!-- 2 --><ScalarVariable name="w_des" valueReference="1" causality="input" variability="continuous" description="desired yaw rate w, CCW positive (twist.angular.z of /velDes)">
      <Real start="0" unit="rad/s"/></ScalarVariable>
    <!-- 3 --><ScalarVariable name="v_fil" valueReference="2" causality="output" variability="continuous" initial="calculated" description="filtered longitudinal velocity (/velDesFil)">
      <Real unit="m/s"/></ScalarVariable>
    <!-- 4 --><ScalarVariable name="w_fil" valueReference="3" causality="output" variability="continuous" initial="calculated" description="filtered yaw rate (/velDesFil)">
      <Real unit="rad/s"/></ScalarVariable>
    <!-- 5 --><ScalarVariable name="phi_hat" valueReference="4" causality="output" variability="continuous" initial="calculated" description="estimated angle of the representative caster">
      <Real unit="rad"/></ScalarVariable>
    <!-- 6 --><ScalarVariable name="w_hat" valueReference="5" causality="output" variability="continuous" initial="calculated" description="estimated rolling rate of the representative caster">
      <Real unit="rad/s"/></ScalarVariable>
    <!-- 7 --><ScalarVariable name="phi_des" valueReference="6" causality="local" variability="continuous" initial="calculated" description="desired caster angle of the command">
      <Real unit="rad"/></ScalarVariable>
    <!-- 8 --><ScalarVariable name="wC_des" valueReference="7" causality="local" variability="continuous" initial="calculated" description="desired caster rolling rate of the command">
      <Real unit="rad/s"/></ScalarVariable>
    <!-- 9 --><ScalarVariable name="dphi" valueReference="8" causality="local" variability="continuous" initial="calculated" description="wrapped angle error, eq. (10)">
      <Real unit="rad"/></ScalarVariable>
    <!-- 10 --><ScalarVariable name="k" valueReference="9" causality="local" variability="continuous" initial="calculated" description="blending gain min(1, |w_hat/w_max|), eq. (12)">
      <Real/></ScalarVariable>
    <!-- 11 --><ScalarVariable name="phi_fil" valueReference="10" causality="local" variability="continuous" initial="calculated" description="filtered caster angle, eq. (11)">
      <Real unit="rad"/></ScalarVariable>
    <!-- 12 --><ScalarVariable name="x_c" valueReference="11" causality="parameter" variability="fixed" initial="exact" description="representative caster swivel axis, x (RF)">
      <Real start="0.40" unit="m"/></ScalarVariable>
    <!-- 13 --><ScalarVariable name="y_c" valueReference="12" causality="parameter" variability="fixed" initial="exact" description="representative caster swivel axis, y (RF)">
      <Real start="-0.25" unit="m"/></ScalarVariable>
    <!-- 14 --><ScalarVariable name="r_c" valueReference="13" causality="parameter" variability="fixed" initial="exact" description="caster wheel radius">
      <Real start="0.05" unit="m"/></ScalarVariable>
    <!-- 15 --><ScalarVariable name="trail_c" valueReference="14" causality="parameter" variability="fixed" initial="exact" description="caster trail: 0 = the paper's trail-free map, &gt; 0 = exact steady state">
      <Real start="0" unit="m"/></ScalarVariable>
    <!-- 16 --><ScalarVariable name="w_max" valueReference="15" causality="parameter" variability="fixed" initial="exact" description="rolling rate at which the filter follows the command fully, eq. (12)">
      <Real start="100" unit="rad/s"/></ScalarVariable>
    <!-- 17 --><ScalarVariable name="T_phi" valueReference="16" causality="parameter" variability="fixed" initial="exact" description="time constant of the caster-angle estimator">
      <Real start="0.01" unit="s"/></ScalarVariable>
    <!-- 18 --><ScalarVariable name="T_w" valueReference="17" causality="parameter" variability="fixed" initial="exact" description="time constant of the rolling-rate estimator">
      <Real start="0.01" unit="s"/></ScalarVariable>
    <!-- 19 --><ScalarVariable name="phi_hat_init" valueReference="18" causality="parameter" variability="fixed" initial="exact" description="initial caster-angle estimate (0: trailing forward, eq. 13)">
      <Real start="0" unit="rad"/></ScalarVariable>
    <!-- 20 --><ScalarVariable name="w_hat_init" valueReference="19" causality="parameter" variability="fixed" initial="exact" description="initial rolling-rate estimate">
      <Real start="0" unit="rad/s"/></ScalarVariable>
    <!-- 21 --><ScalarVariable name="h_int" valueReference="20" causality="parameter" variability="fixed" initial="exact" description="internal step">
      <Real start="0.001" unit="s"/></ScalarVariable>
    <!-- 22 --><ScalarVariable name="v_eps" valueReference="21" causality="parameter" variability="fixed" initial="exact" description="standstill threshold on the swivel-point speed">
      <Real start="1e-6" unit="m/s"/></ScalarVariable>
  </ModelVariables>
  <ModelStructure>
    <Outputs>
      <Unknown index="3" dependencies="1 2"/>
      <Unknown index="4" dependencies="1 2"/>
      <Unknown index="5" dependencies=""/>
      <Unknown index="6" dependencies=""/>
    </Outputs>
    <InitialUnknowns>
      <Unknown index="3"/>
      <Unknown index="4"/>
      <Unknown index="5"/>
      <Unknown index="6"/>
    </InitialUnknowns>
  </ModelStructure>
</fmiModelDescription>
