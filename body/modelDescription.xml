<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription
  fmiVersion="2.0"
  modelName="Body"
  guid="{0f7e1b52-9c3d-4e8a-b6a1-3d2c5e7f9a10}"
  description="Rigid vehicle body in heave, pitch and roll (small angles), driven by four corner forces, stepped exactly"
  author="QuarterCar developers"
  version="0.1.0"
  generationTool="QuarterCar fmu-build"
  variableNamingConvention="flat"
  numberOfEventIndicators="0">

  <ModelExchange
    modelIdentifier="Body"
    needsExecutionTool="false"
    completedIntegratorStepNotNeeded="true"
    canBeInstantiatedOnlyOncePerProcess="false"
    canNotUseMemoryManagementFunctions="true"
    canGetAndSetFMUstate="true"
    canSerializeFMUstate="true"
    providesDirectionalDerivative="false"/>
  <CoSimulation
    modelIdentifier="Body"
    needsExecutionTool="false"
    canHandleVariableCommunicationStepSize="true"
    canInterpolateInputs="false"
    maxOutputDerivativeOrder="0"
    canRunAsynchronuously="false"
    canBeInstantiatedOnlyOncePerProcess="false"
    canNotUseMemoryManagementFunctions="true"
    canGetAndSetFMUstate="true"
    canSerializeFMUstate="true"
    providesDirectionalDerivative="false"/>

  <UnitDefinitions>
    <Unit name="kg"><BaseUnit kg="1"/></Unit>
    <Unit name="kg.m2"><BaseUnit kg="1" m="2"/></Unit>
    <Unit name="m"><BaseUnit m="1"/></Unit>
    <Unit name="m/s"><BaseUnit m="1" s="-1"/></Unit>
    <Unit name="m/s2"><BaseUnit m="1" s="-2"/></Unit>
    <Unit name="rad"><BaseUnit rad="1"/></Unit>
    <Unit name="rad/s"><BaseUnit rad="1" s="-1"/></Unit>
    <Unit name="rad/s2"><BaseUnit rad="1" s="-2"/></Unit>
    <Unit name="N"><BaseUnit kg="1" m="1" s="-2"/></Unit>
  </UnitDefinitions>

  <LogCategories>
    <Category name="logEvents" description="Lifecycle events: instantiation, initialization, reset"/>
    <Category name="logStatusWarning" description="Calls that returned fmi2Warning"/>
    <Category name="logStatusDiscard" description="Calls that returned fmi2Discard"/>
    <Category name="logStatusError" description="Calls that returned fmi2Error, with the reason"/>
    <Category name="logStatusFatal" description="Calls that returned fmi2Fatal, with the reason"/>
  </LogCategories>

  <DefaultExperiment startTime="0" stopTime="2" stepSize="1e-3"/>

  <ModelVariables>
    <!-- 1 --> <ScalarVariable name="m_B" valueReference="1" causality="parameter" variability="fixed" initial="exact" description="Sprung (body) mass, all four corners together">
      <Real unit="kg" start="1400" min="0"/></ScalarVariable>
    <!-- 2 --> <ScalarVariable name="I_pitch" valueReference="2" causality="parameter" variability="fixed" initial="exact" description="Pitch moment of inertia about the centre of gravity">
      <Real unit="kg.m2" start="2500" min="0"/></ScalarVariable>
    <!-- 3 --> <ScalarVariable name="I_roll" valueReference="3" causality="parameter" variability="fixed" initial="exact" description="Roll moment of inertia about the centre of gravity">
      <Real unit="kg.m2" start="500" min="0"/></ScalarVariable>
    <!-- 4 --> <ScalarVariable name="l_f" valueReference="4" causality="parameter" variability="fixed" initial="exact" description="Centre of gravity to the front axle">
      <Real unit="m" start="1.157" min="0"/></ScalarVariable>
    <!-- 5 --> <ScalarVariable name="l_r" valueReference="5" causality="parameter" variability="fixed" initial="exact" description="Centre of gravity to the rear axle">
      <Real unit="m" start="1.543" min="0"/></ScalarVariable>
    <!-- 6 --> <ScalarVariable name="track_f" valueReference="6" causality="parameter" variability="fixed" initial="exact" description="Front track width">
      <Real unit="m" start="1.55" min="0"/></ScalarVariable>
    <!-- 7 --> <ScalarVariable name="track_r" valueReference="7" causality="parameter" variability="fixed" initial="exact" description="Rear track width">
      <Real unit="m" start="1.55" min="0"/></ScalarVariable>
    <!-- 8 --> <ScalarVariable name="F_FL" valueReference="10" causality="input" variability="continuous" description="Force on the body at the front left corner, positive up">
      <Real unit="N" start="0"/></ScalarVariable>
    <!-- 9 --> <ScalarVariable name="F_FR" valueReference="11" causality="input" variability="continuous" description="Force on the body at the front right corner, positive up">
      <Real unit="N" start="0"/></ScalarVariable>
    <!-- 10 --> <ScalarVariable name="F_RL" valueReference="12" causality="input" variability="continuous" description="Force on the body at the rear left corner, positive up">
      <Real unit="N" start="0"/></ScalarVariable>
    <!-- 11 --> <ScalarVariable name="F_RR" valueReference="13" causality="input" variability="continuous" description="Force on the body at the rear right corner, positive up">
      <Real unit="N" start="0"/></ScalarVariable>
    <!-- 12 --> <ScalarVariable name="heave" valueReference="20" causality="output" variability="continuous" initial="calculated" description="Body heave of the centre of gravity from static equilibrium, positive up">
      <Real unit="m"/></ScalarVariable>
    <!-- 13 --> <ScalarVariable name="pitch" valueReference="21" causality="output" variability="continuous" initial="calculated" description="Pitch angle, positive nose up">
      <Real unit="rad"/></ScalarVariable>
    <!-- 14 --> <ScalarVariable name="roll" valueReference="22" causality="output" variability="continuous" initial="calculated" description="Roll angle, positive left side up">
      <Real unit="rad"/></ScalarVariable>
    <!-- 15 --> <ScalarVariable name="heaveRate" valueReference="23" causality="output" variability="continuous" initial="calculated" description="Rate of heave">
      <Real unit="m/s" derivative="12"/></ScalarVariable>
    <!-- 16 --> <ScalarVariable name="pitchRate" valueReference="24" causality="output" variability="continuous" initial="calculated" description="Rate of pitch">
      <Real unit="rad/s" derivative="13"/></ScalarVariable>
    <!-- 17 --> <ScalarVariable name="rollRate" valueReference="25" causality="output" variability="continuous" initial="calculated" description="Rate of roll">
      <Real unit="rad/s" derivative="14"/></ScalarVariable>
    <!-- 18 --> <ScalarVariable name="heaveAcc" valueReference="26" causality="output" variability="continuous" initial="calculated" description="Acceleration of heave">
      <Real unit="m/s2" derivative="15"/></ScalarVariable>
    <!-- 19 --> <ScalarVariable name="pitchAcc" valueReference="27" causality="output" variability="continuous" initial="calculated" description="Acceleration of pitch">
      <Real unit="rad/s2" derivative="16"/></ScalarVariable>
    <!-- 20 --> <ScalarVariable name="rollAcc" valueReference="28" causality="output" variability="continuous" initial="calculated" description="Acceleration of roll">
      <Real unit="rad/s2" derivative="17"/></ScalarVariable>
    <!-- 21 --> <ScalarVariable name="z_FL" valueReference="30" causality="output" variability="continuous" initial="calculated" description="Vertical displacement of the body at the front left corner, positive up">
      <Real unit="m"/></ScalarVariable>
    <!-- 22 --> <ScalarVariable name="v_FL" valueReference="31" causality="output" variability="continuous" initial="calculated" description="Vertical velocity of the body at the front left corner, positive up">
      <Real unit="m/s"/></ScalarVariable>
    <!-- 23 --> <ScalarVariable name="z_FR" valueReference="32" causality="output" variability="continuous" initial="calculated" description="Vertical displacement of the body at the front right corner, positive up">
      <Real unit="m"/></ScalarVariable>
    <!-- 24 --> <ScalarVariable name="v_FR" valueReference="33" causality="output" variability="continuous" initial="calculated" description="Vertical velocity of the body at the front right corner, positive up">
      <Real unit="m/s"/></ScalarVariable>
    <!-- 25 --> <ScalarVariable name="z_RL" valueReference="34" causality="output" variability="continuous" initial="calculated" description="Vertical displacement of the body at the rear left corner, positive up">
      <Real unit="m"/></ScalarVariable>
    <!-- 26 --> <ScalarVariable name="v_RL" valueReference="35" causality="output" variability="continuous" initial="calculated" description="Vertical velocity of the body at the rear left corner, positive up">
      <Real unit="m/s"/></ScalarVariable>
    <!-- 27 --> <ScalarVariable name="z_RR" valueReference="36" causality="output" variability="continuous" initial="calculated" description="Vertical displacement of the body at the rear right corner, positive up">
      <Real unit="m"/></ScalarVariable>
    <!-- 28 --> <ScalarVariable name="v_RR" valueReference="37" causality="output" variability="continuous" initial="calculated" description="Vertical velocity of the body at the rear right corner, positive up">
      <Real unit="m/s"/></ScalarVariable>
  </ModelVariables>

  <ModelStructure>
    <!-- Knowns: inputs F_FL..F_RR (8-11); states heave, pitch, roll and their rates (12-17).
         Coefficients are 1 (constant) or depend on the fixed parameters (fixed). -->
    <Outputs>
      <Unknown index="12" dependencies="12" dependenciesKind="constant"/>
      <Unknown index="13" dependencies="13" dependenciesKind="constant"/>
      <Unknown index="14" dependencies="14" dependenciesKind="constant"/>
      <Unknown index="15" dependencies="15" dependenciesKind="constant"/>
      <Unknown index="16" dependencies="16" dependenciesKind="constant"/>
      <Unknown index="17" dependencies="17" dependenciesKind="constant"/>
      <Unknown index="18" dependencies="8 9 10 11" dependenciesKind="fixed fixed fixed fixed"/>
      <Unknown index="19" dependencies="8 9 10 11" dependenciesKind="fixed fixed fixed fixed"/>
      <Unknown index="20" dependencies="8 9 10 11" dependenciesKind="fixed fixed fixed fixed"/>
      <Unknown index="21" dependencies="12 13 14" dependenciesKind="constant fixed fixed"/>
      <Unknown index="22" dependencies="15 16 17" dependenciesKind="constant fixed fixed"/>
      <Unknown index="23" dependencies="12 13 14" dependenciesKind="constant fixed fixed"/>
      <Unknown index="24" dependencies="15 16 17" dependenciesKind="constant fixed fixed"/>
      <Unknown index="25" dependencies="12 13 14" dependenciesKind="constant fixed fixed"/>
      <Unknown index="26" dependencies="15 16 17" dependenciesKind="constant fixed fixed"/>
      <Unknown index="27" dependencies="12 13 14" dependenciesKind="constant fixed fixed"/>
      <Unknown index="28" dependencies="15 16 17" dependenciesKind="constant fixed fixed"/>
    </Outputs>
    <Derivatives>
      <Unknown index="15" dependencies="15" dependenciesKind="constant"/>
      <Unknown index="16" dependencies="16" dependenciesKind="constant"/>
      <Unknown index="17" dependencies="17" dependenciesKind="constant"/>
      <Unknown index="18" dependencies="8 9 10 11" dependenciesKind="fixed fixed fixed fixed"/>
      <Unknown index="19" dependencies="8 9 10 11" dependenciesKind="fixed fixed fixed fixed"/>
      <Unknown index="20" dependencies="8 9 10 11" dependenciesKind="fixed fixed fixed fixed"/>
    </Derivatives>
    <InitialUnknowns>
      <Unknown index="12" dependencies=""/>
      <Unknown index="13" dependencies=""/>
      <Unknown index="14" dependencies=""/>
      <Unknown index="15" dependencies=""/>
      <Unknown index="16" dependencies=""/>
      <Unknown index="17" dependencies=""/>
      <Unknown index="18" dependencies="8 9 10 11"/>
      <Unknown index="19" dependencies="8 9 10 11"/>
      <Unknown index="20" dependencies="8 9 10 11"/>
      <Unknown index="21" dependencies=""/>
      <Unknown index="22" dependencies=""/>
      <Unknown index="23" dependencies=""/>
      <Unknown index="24" dependencies=""/>
      <Unknown index="25" dependencies=""/>
      <Unknown index="26" dependencies=""/>
      <Unknown index="27" dependencies=""/>
      <Unknown index="28" dependencies=""/>
    </InitialUnknowns>
  </ModelStructure>
</fmiModelDescription>
