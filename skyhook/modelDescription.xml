<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription
  fmiVersion="2.0"
  modelName="Skyhook"
  guid="{4a480228-0f92-43bc-b028-eb5269c426d4}"
  description="Skyhook damper controller for an active suspension: F_A = -c_sky * v_A, optionally saturated at F_max"
  author="QuarterCar developers"
  version="0.1.0"
  generationTool="QuarterCar fmu-build"
  variableNamingConvention="flat"
  numberOfEventIndicators="0">

  <CoSimulation
    modelIdentifier="Skyhook"
    needsExecutionTool="false"
    canHandleVariableCommunicationStepSize="true"
    canInterpolateInputs="false"
    maxOutputDerivativeOrder="0"
    canRunAsynchronuously="false"
    canBeInstantiatedOnlyOncePerProcess="false"
    canNotUseMemoryManagementFunctions="true"
    canGetAndSetFMUstate="true"
    canSerializeFMUstate="true"
    providesDirectionalDerivative="true"/>

  <UnitDefinitions>
    <Unit name="m/s"><BaseUnit m="1" s="-1"/></Unit>
    <Unit name="N"><BaseUnit kg="1" m="1" s="-2"/></Unit>
    <Unit name="N.s/m"><BaseUnit kg="1" s="-1"/></Unit>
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
    <!-- 1 --> <ScalarVariable name="c_sky" valueReference="1" causality="parameter" variability="tunable" initial="exact" description="Skyhook damping: force per unit body velocity">
      <Real unit="N.s/m" start="2000" min="0"/></ScalarVariable>
    <!-- 2 --> <ScalarVariable name="F_max" valueReference="2" causality="parameter" variability="tunable" initial="exact" description="Actuator force limit |F_A| (0 = no limit)">
      <Real unit="N" start="0" min="0"/></ScalarVariable>
    <!-- 3 --> <ScalarVariable name="v_A" valueReference="10" causality="input" variability="continuous" description="Body velocity, positive up">
      <Real unit="m/s" start="0"/></ScalarVariable>
    <!-- 4 --> <ScalarVariable name="v_R" valueReference="11" causality="input" variability="continuous" description="Wheel velocity, positive up (not used by the ideal skyhook law; available for other laws)">
      <Real unit="m/s" start="0"/></ScalarVariable>
    <!-- 5 --> <ScalarVariable name="F_A" valueReference="20" causality="output" variability="continuous" initial="calculated" description="Actuator force between body and wheel, positive pushes the body up">
      <Real unit="N"/></ScalarVariable>
  </ModelVariables>

  <ModelStructure>
    <Outputs>
      <Unknown index="5" dependencies="3" dependenciesKind="dependent"/>
    </Outputs>
    <InitialUnknowns>
      <Unknown index="5" dependencies="1 2 3"/>
    </InitialUnknowns>
  </ModelStructure>
</fmiModelDescription>
