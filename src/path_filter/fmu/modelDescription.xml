<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription
  fmiVersion="2.0"
  modelName="PathFilter"
  guid="{0c7b5f0e-8a43-4a4f-b6a1-3d2f1e9c7a10}"
  description="Caster-aware feed-forward Path Filter of the ActiveShuttle (Schroeder, Lenord, Lange 2019, eqs. 10-12), with the estimator of its section 6 from the measured motion as an option"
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
    <Unit name="kg"><BaseUnit kg="1"/></Unit>
    <Unit name="m/s"><BaseUnit m="1" s="-1"/></Unit>
    <Unit name="rad"/>
    <Unit name="rad/s"><BaseUnit s="-1"/></Unit>
    <Unit name="rad/m"><BaseUnit m="-1"/></Unit>
    <Unit name="N m"><BaseUnit kg="1" m="2" s="-2"/></Unit>
  </UnitDefinitions>
  <DefaultExperiment startTime="0" stepSize="0.001"/>
  <ModelVariables>
    <!-- 1 --><ScalarVariable name="v_des" valueReference="0" causality="input" variability="continuous" description="desired longitudinal velocity v (twist.linear.x of /velDes)">
      <Real start="0" unit="m/s"/></ScalarVariable>
    <!-- 2 --><ScalarVariable name="w_des" valueReference="1" causality="input" variability="continuous" description="desired yaw rate w, CCW positive (twist.angular.z of /velDes)">
      <Real start="0" unit="rad/s"/></ScalarVariable>
    <!-- 3 --><ScalarVariable name="v_meas" valueReference="22" causality="input" variability="continuous" description="measured longitudinal velocity, from the driven wheels' speeds (estimator 1)">
      <Real start="0" unit="m/s"/></ScalarVariable>
    <!-- 4 --><ScalarVariable name="w_meas" valueReference="23" causality="input" variability="continuous" description="measured yaw rate, from the driven wheels' speeds (estimator 1)">
      <Real start="0" unit="rad/s"/></ScalarVariable>
    <!-- 5 --><ScalarVariable name="v_fil" valueReference="2" causality="output" variability="continuous" initial="calculated" description="filtered longitudinal velocity (/velDesFil)">
      <Real unit="m/s"/></ScalarVariable>
    <!-- 6 --><ScalarVariable name="w_fil" valueReference="3" causality="output" variability="continuous" initial="calculated" description="filtered yaw rate (/velDesFil)">
      <Real unit="rad/s"/></ScalarVariable>
    <!-- 7 --><ScalarVariable name="phi_hat" valueReference="4" causality="output" variability="continuous" initial="calculated" description="estimated angle of the representative caster">
      <Real unit="rad"/></ScalarVariable>
    <!-- 8 --><ScalarVariable name="w_hat" valueReference="5" causality="output" variability="continuous" initial="calculated" description="estimated rolling rate of the representative caster (estimator 1: from the measured motion)">
      <Real unit="rad/s"/></ScalarVariable>
    <!-- 9 --><ScalarVariable name="phi_des" valueReference="6" causality="local" variability="continuous" initial="calculated" description="desired caster angle of the command">
      <Real unit="rad"/></ScalarVariable>
    <!-- 10 --><ScalarVariable name="wC_des" valueReference="7" causality="local" variability="continuous" initial="calculated" description="desired caster rolling rate of the command">
      <Real unit="rad/s"/></ScalarVariable>
    <!-- 11 --><ScalarVariable name="dphi" valueReference="8" causality="local" variability="continuous" initial="calculated" description="wrapped angle error, eq. (10)">
      <Real unit="rad"/></ScalarVariable>
    <!-- 12 --><ScalarVariable name="k" valueReference="9" causality="local" variability="continuous" initial="calculated" description="blending gain min(1, |w_hat/w_max|), eq. (12)">
      <Real/></ScalarVariable>
    <!-- 13 --><ScalarVariable name="phi_fil" valueReference="10" causality="local" variability="continuous" initial="calculated" description="filtered caster angle, eq. (11)">
      <Real unit="rad"/></ScalarVariable>
    <!-- 14 --><ScalarVariable name="v_target" valueReference="24" causality="local" variability="continuous" initial="calculated" description="estimator 1: the motion the output moves towards within the acceleration budget, v">
      <Real unit="m/s"/></ScalarVariable>
    <!-- 15 --><ScalarVariable name="w_target" valueReference="25" causality="local" variability="continuous" initial="calculated" description="estimator 1: the motion the output moves towards within the acceleration budget, w">
      <Real unit="rad/s"/></ScalarVariable>
    <!-- 16 --><ScalarVariable name="yaw_debt" valueReference="26" causality="local" variability="continuous" initial="calculated" description="estimator 1: commanded yaw not yet given in this motion">
      <Real unit="rad"/></ScalarVariable>
    <!-- 17 --><ScalarVariable name="reversal" valueReference="1001" causality="local" variability="discrete" initial="calculated" description="estimator 1: 0 blending; +1 or -1 driving through a reversal, the caster's flip seeded towards increasing or decreasing phi_hat">
      <Integer/></ScalarVariable>
    <!-- 18 --><ScalarVariable name="x_c" valueReference="11" causality="parameter" variability="fixed" initial="exact" description="representative caster swivel axis, x (RF)">
      <Real start="0.40" unit="m"/></ScalarVariable>
    <!-- 19 --><ScalarVariable name="y_c" valueReference="12" causality="parameter" variability="fixed" initial="exact" description="representative caster swivel axis, y (RF)">
      <Real start="-0.25" unit="m"/></ScalarVariable>
    <!-- 20 --><ScalarVariable name="r_c" valueReference="13" causality="parameter" variability="fixed" initial="exact" description="caster wheel radius">
      <Real start="0.05" unit="m"/></ScalarVariable>
    <!-- 21 --><ScalarVariable name="trail_c" valueReference="14" causality="parameter" variability="fixed" initial="exact" description="caster trail: 0 = the paper's trail-free map, &gt; 0 = exact steady state (estimator 1 needs it)">
      <Real start="0" unit="m"/></ScalarVariable>
    <!-- 22 --><ScalarVariable name="w_max" valueReference="15" causality="parameter" variability="fixed" initial="exact" description="rolling rate at which the filter follows the command fully, eq. (12)">
      <Real start="100" unit="rad/s"/></ScalarVariable>
    <!-- 23 --><ScalarVariable name="T_phi" valueReference="16" causality="parameter" variability="fixed" initial="exact" description="time constant of the caster-angle estimator (estimator 0)">
      <Real start="0.01" unit="s"/></ScalarVariable>
    <!-- 24 --><ScalarVariable name="T_w" valueReference="17" causality="parameter" variability="fixed" initial="exact" description="time constant of the rolling-rate estimator (estimator 0)">
      <Real start="0.01" unit="s"/></ScalarVariable>
    <!-- 25 --><ScalarVariable name="phi_hat_init" valueReference="18" causality="parameter" variability="fixed" initial="exact" description="initial caster-angle estimate (0: trailing forward, eq. 13)">
      <Real start="0" unit="rad"/></ScalarVariable>
    <!-- 26 --><ScalarVariable name="w_hat_init" valueReference="19" causality="parameter" variability="fixed" initial="exact" description="initial rolling-rate estimate (estimator 0)">
      <Real start="0" unit="rad/s"/></ScalarVariable>
    <!-- 27 --><ScalarVariable name="h_int" valueReference="20" causality="parameter" variability="fixed" initial="exact" description="internal step">
      <Real start="0.001" unit="s"/></ScalarVariable>
    <!-- 28 --><ScalarVariable name="v_eps" valueReference="21" causality="parameter" variability="fixed" initial="exact" description="standstill threshold on the swivel-point speed">
      <Real start="1e-6" unit="m/s"/></ScalarVariable>
    <!-- 29 --><ScalarVariable name="estimator" valueReference="1000" causality="parameter" variability="fixed" initial="exact" description="caster estimator: 0 = the paper's two first-order lags, 1 = the caster kinematics driven by the measured motion v_meas, w_meas (with the acceleration budget and the drive-through reversal)">
      <Integer start="0"/></ScalarVariable>
    <!-- 30 --><ScalarVariable name="mass" valueReference="27" causality="parameter" variability="fixed" initial="exact" description="estimator 1: vehicle mass the acceleration budget is sized for (the heaviest load)">
      <Real start="250" unit="kg"/></ScalarVariable>
    <!-- 31 --><ScalarVariable name="T_max" valueReference="28" causality="parameter" variability="fixed" initial="exact" description="estimator 1: drive torque limit at each driven wheel">
      <Real start="8" unit="N m"/></ScalarVariable>
    <!-- 32 --><ScalarVariable name="torque_share" valueReference="29" causality="parameter" variability="fixed" initial="exact" description="estimator 1: share of T_max that the output's accelerations may need at each driven wheel">
      <Real start="0.4"/></ScalarVariable>
    <!-- 33 --><ScalarVariable name="r_w" valueReference="30" causality="parameter" variability="fixed" initial="exact" description="estimator 1: driven-wheel radius">
      <Real start="0.1" unit="m"/></ScalarVariable>
    <!-- 34 --><ScalarVariable name="gauge" valueReference="31" causality="parameter" variability="fixed" initial="exact" description="estimator 1: driven-wheel gauge">
      <Real start="0.4" unit="m"/></ScalarVariable>
    <!-- 35 --><ScalarVariable name="k_z" valueReference="32" causality="parameter" variability="fixed" initial="exact" description="estimator 1: yaw radius of gyration of the loaded vehicle">
      <Real start="0.3" unit="m"/></ScalarVariable>
    <!-- 36 --><ScalarVariable name="lead_angle" valueReference="33" causality="parameter" variability="fixed" initial="exact" description="estimator 1: a command within this of a half turn from the caster is driven through (the caster leads and flips), until the caster is within this of the command">
      <Real start="0.5" unit="rad"/></ScalarVariable>
    <!-- 37 --><ScalarVariable name="flip_curvature" valueReference="34" causality="parameter" variability="fixed" initial="exact" description="estimator 1: path curvature added while driving through, which decides the way the casters flip">
      <Real start="0.04" unit="rad/m"/></ScalarVariable>
    <!-- 38 --><ScalarVariable name="T_yaw" valueReference="35" causality="parameter" variability="fixed" initial="exact" description="estimator 1: time constant in which the yaw held back is caught up (0: never)">
      <Real start="0.5" unit="s"/></ScalarVariable>
  </ModelVariables>
  <ModelStructure>
    <Outputs>
      <Unknown index="5" dependencies="1 2"/>
      <Unknown index="6" dependencies="1 2"/>
      <Unknown index="7" dependencies=""/>
      <Unknown index="8" dependencies="3 4"/>
    </Outputs>
    <InitialUnknowns>
      <Unknown index="5"/>
      <Unknown index="6"/>
      <Unknown index="7"/>
      <Unknown index="8"/>
    </InitialUnknowns>
  </ModelStructure>
</fmiModelDescription>
