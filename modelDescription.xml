<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription
  fmiVersion="2.0"
  modelName="QuarterCar"
  guid="{61588c91-2c8a-4da9-9de2-5a5e86ebe334}"
  description="Linear 2-DOF quarter-car suspension (body m_A, wheel m_R): Co-Simulation stepped exactly with the matrix exponential, and Model Exchange"
  author="QuarterCar developers"
  version="0.1.0"
  generationTool="QuarterCar build.rs"
  variableNamingConvention="flat"
  numberOfEventIndicators="3">

  <ModelExchange
    modelIdentifier="QuarterCar"
    needsExecutionTool="false"
    completedIntegratorStepNotNeeded="false"
    canBeInstantiatedOnlyOncePerProcess="false"
    canNotUseMemoryManagementFunctions="true"
    canGetAndSetFMUstate="true"
    canSerializeFMUstate="true"
    providesDirectionalDerivative="true"/>

  <CoSimulation
    modelIdentifier="QuarterCar"
    needsExecutionTool="false"
    canHandleVariableCommunicationStepSize="true"
    canInterpolateInputs="true"
    maxOutputDerivativeOrder="2"
    canRunAsynchronuously="false"
    canBeInstantiatedOnlyOncePerProcess="false"
    canNotUseMemoryManagementFunctions="true"
    canGetAndSetFMUstate="true"
    canSerializeFMUstate="true"
    providesDirectionalDerivative="true"/>

  <UnitDefinitions>
    <Unit name="kg"><BaseUnit kg="1"/></Unit>
    <Unit name="m"><BaseUnit m="1"/></Unit>
    <Unit name="m/s"><BaseUnit m="1" s="-1"/></Unit>
    <Unit name="m/s2"><BaseUnit m="1" s="-2"/></Unit>
    <Unit name="N"><BaseUnit kg="1" m="1" s="-2"/></Unit>
    <Unit name="N/m"><BaseUnit kg="1" s="-2"/></Unit>
    <Unit name="N.s/m"><BaseUnit kg="1" s="-1"/></Unit>
    <Unit name="s"><BaseUnit s="1"/></Unit>
    <Unit name="Hz"><BaseUnit s="-1"/></Unit>
    <Unit name="1"><BaseUnit/></Unit>
  </UnitDefinitions>

  <LogCategories>
    <Category name="logEvents" description="Lifecycle events: instantiation, initialization, new step size (discretization rebuilt), reset"/>
    <Category name="logStatusWarning" description="Calls that returned fmi2Warning"/>
    <Category name="logStatusDiscard" description="Calls that returned fmi2Discard"/>
    <Category name="logStatusError" description="Calls that returned fmi2Error, with the reason"/>
    <Category name="logStatusFatal" description="Calls that returned fmi2Fatal, with the reason"/>
  </LogCategories>

  <DefaultExperiment startTime="0" stopTime="2" stepSize="1e-3"/>

  <ModelVariables>
    <!-- 1 --> <ScalarVariable name="m_A" valueReference="1" causality="parameter" variability="tunable" initial="exact" description="Body (sprung) mass, a quarter of the car body">
      <Real unit="kg" start="317.5" min="0"/></ScalarVariable>
    <!-- 2 --> <ScalarVariable name="m_R" valueReference="2" causality="parameter" variability="tunable" initial="exact" description="Wheel (unsprung) mass: wheel, axle share and suspension parts">
      <Real unit="kg" start="45.4" min="0"/></ScalarVariable>
    <!-- 3 --> <ScalarVariable name="c_A" valueReference="3" causality="parameter" variability="tunable" initial="exact" description="Suspension spring stiffness between body and wheel">
      <Real unit="N/m" start="22000" min="0"/></ScalarVariable>
    <!-- 4 --> <ScalarVariable name="d_A" valueReference="4" causality="parameter" variability="tunable" initial="exact" description="Suspension damper coefficient between body and wheel (the seed's d)">
      <Real unit="N.s/m" start="1500" min="0"/></ScalarVariable>
    <!-- 5 --> <ScalarVariable name="c_R" valueReference="5" causality="parameter" variability="tunable" initial="exact" description="Tyre vertical stiffness between wheel and road">
      <Real unit="N/m" start="192000" min="0"/></ScalarVariable>
    <!-- 6 --> <ScalarVariable name="d_R" valueReference="6" causality="parameter" variability="tunable" initial="exact" description="Tyre vertical damping between wheel and road">
      <Real unit="N.s/m" start="0" min="0"/></ScalarVariable>
    <!-- 7 --> <ScalarVariable name="g" valueReference="7" causality="parameter" variability="tunable" initial="exact" description="Gravitational acceleration; sets the static tyre load (m_A + m_R)*g">
      <Real unit="m/s2" start="9.81" min="0"/></ScalarVariable>
    <!-- 8 --> <ScalarVariable name="bodyFixed" valueReference="8" causality="parameter" variability="fixed" initial="exact" description="Hold the body still: the wheel-only model the seed report analyses">
      <Boolean start="false"/></ScalarVariable>
    <!-- 9 --> <ScalarVariable name="y_S" valueReference="10" causality="input" variability="continuous" description="Road displacement under the tyre, from static equilibrium, positive up">
      <Real unit="m" start="0"/></ScalarVariable>
    <!-- 10 --> <ScalarVariable name="F_A" valueReference="11" causality="input" variability="continuous" description="Actuator force between body and wheel; positive pushes the body up and the wheel down">
      <Real unit="N" start="0"/></ScalarVariable>
    <!-- 11 --> <ScalarVariable name="y_A" valueReference="20" causality="output" variability="continuous" initial="calculated" description="Body displacement from static equilibrium, positive up">
      <Real unit="m"/></ScalarVariable>
    <!-- 12 --> <ScalarVariable name="y_R" valueReference="21" causality="output" variability="continuous" initial="calculated" description="Wheel displacement from static equilibrium, positive up">
      <Real unit="m"/></ScalarVariable>
    <!-- 13 --> <ScalarVariable name="v_A" valueReference="22" causality="output" variability="continuous" initial="calculated" description="Body velocity, positive up">
      <Real unit="m/s"/></ScalarVariable>
    <!-- 14 --> <ScalarVariable name="v_R" valueReference="23" causality="output" variability="continuous" initial="calculated" description="Wheel velocity, positive up">
      <Real unit="m/s"/></ScalarVariable>
    <!-- 15 --> <ScalarVariable name="a_A" valueReference="24" causality="output" variability="continuous" initial="calculated" description="Body acceleration, positive up">
      <Real unit="m/s2"/></ScalarVariable>
    <!-- 16 --> <ScalarVariable name="a_R" valueReference="25" causality="output" variability="continuous" initial="calculated" description="Wheel acceleration, positive up">
      <Real unit="m/s2"/></ScalarVariable>
    <!-- 17 --> <ScalarVariable name="suspensionTravel" valueReference="26" causality="output" variability="continuous" initial="calculated" description="Suspension travel y_A - y_R (positive = extension)">
      <Real unit="m"/></ScalarVariable>
    <!-- 18 --> <ScalarVariable name="tireDeflection" valueReference="27" causality="output" variability="continuous" initial="calculated" description="Tyre deflection y_R - y_S (negative = tyre compressed beyond static)">
      <Real unit="m"/></ScalarVariable>
    <!-- 19 --> <ScalarVariable name="tireForce" valueReference="28" causality="output" variability="continuous" initial="calculated" description="Dynamic tyre force on the wheel, positive up: -c_R*(y_R - y_S) - d_R*(v_R - der(y_S))">
      <Real unit="N"/></ScalarVariable>
    <!-- 20 --> <ScalarVariable name="der(y_A)" valueReference="30" causality="local" variability="continuous" initial="calculated" description="Time derivative of the state y_A (Model Exchange)">
      <Real unit="m/s" derivative="11"/></ScalarVariable>
    <!-- 21 --> <ScalarVariable name="der(v_A)" valueReference="31" causality="local" variability="continuous" initial="calculated" description="Time derivative of the state v_A (Model Exchange)">
      <Real unit="m/s2" derivative="13"/></ScalarVariable>
    <!-- 22 --> <ScalarVariable name="der(y_R)" valueReference="32" causality="local" variability="continuous" initial="calculated" description="Time derivative of the state y_R (Model Exchange)">
      <Real unit="m/s" derivative="12"/></ScalarVariable>
    <!-- 23 --> <ScalarVariable name="der(v_R)" valueReference="33" causality="local" variability="continuous" initial="calculated" description="Time derivative of the state v_R (Model Exchange)">
      <Real unit="m/s2" derivative="14"/></ScalarVariable>
    <!-- 24 --> <ScalarVariable name="tireLiftOff" valueReference="40" causality="parameter" variability="fixed" initial="exact" description="The tyre only pushes: when the total tyre force would be negative the wheel leaves the road">
      <Boolean start="false"/></ScalarVariable>
    <!-- 25 --> <ScalarVariable name="travelLimit" valueReference="41" causality="parameter" variability="fixed" initial="exact" description="Suspension travel beyond which the bump stops engage (0 = no bump stops)">
      <Real unit="m" start="0" min="0"/></ScalarVariable>
    <!-- 26 --> <ScalarVariable name="c_stop" valueReference="42" causality="parameter" variability="fixed" initial="exact" description="Bump-stop stiffness, acting on the travel beyond travelLimit">
      <Real unit="N/m" start="500000" min="0"/></ScalarVariable>
    <!-- 27 --> <ScalarVariable name="roadType" valueReference="50" causality="parameter" variability="fixed" initial="exact" description="Built-in road profile added to y_S: 0 none, 1 step, 2 ramp, 3 half-sine bump, 4 haversine bump, 5 pothole, 6 sine, 7 ISO 8608">
      <Integer start="0" min="0" max="7"/></ScalarVariable>
    <!-- 28 --> <ScalarVariable name="roadHeight" valueReference="51" causality="parameter" variability="fixed" initial="exact" description="Height of the step, ramp or bump, depth of the pothole, amplitude of the sine">
      <Real unit="m" start="0.05"/></ScalarVariable>
    <!-- 29 --> <ScalarVariable name="roadLength" valueReference="52" causality="parameter" variability="fixed" initial="exact" description="Length of the ramp, bump or pothole along the road">
      <Real unit="m" start="1" min="0"/></ScalarVariable>
    <!-- 30 --> <ScalarVariable name="roadStart" valueReference="53" causality="parameter" variability="fixed" initial="exact" description="Time at which the road feature (or the ISO road) starts">
      <Real unit="s" start="0"/></ScalarVariable>
    <!-- 31 --> <ScalarVariable name="roadFrequency" valueReference="54" causality="parameter" variability="fixed" initial="exact" description="Frequency of the sine road">
      <Real unit="Hz" start="1" min="0"/></ScalarVariable>
    <!-- 32 --> <ScalarVariable name="v" valueReference="55" causality="parameter" variability="fixed" initial="exact" description="Vehicle speed: maps road lengths and spatial frequencies to time">
      <Real unit="m/s" start="20" min="0"/></ScalarVariable>
    <!-- 33 --> <ScalarVariable name="roadClass" valueReference="56" causality="parameter" variability="fixed" initial="exact" description="ISO 8608 road class, 1 = A ... 8 = H (Gd(n0) = 16e-6 m3 times 4 per class)">
      <Integer start="2" min="1" max="8"/></ScalarVariable>
    <!-- 34 --> <ScalarVariable name="w" valueReference="57" causality="parameter" variability="fixed" initial="exact" description="ISO 8608 waviness: Gd(n) = Gd(n0) (n/n0)^-w">
      <Real unit="1" start="2" min="0"/></ScalarVariable>
    <!-- 35 --> <ScalarVariable name="roadSeed" valueReference="58" causality="parameter" variability="fixed" initial="exact" description="Seed of the ISO 8608 phases (same seed, same road)">
      <Integer start="1"/></ScalarVariable>
    <!-- 36 --> <ScalarVariable name="y_road" valueReference="29" causality="output" variability="continuous" initial="calculated" description="Effective road displacement under the tyre: y_S plus the built-in profile">
      <Real unit="m"/></ScalarVariable>
    <!-- 37 --> <ScalarVariable name="contact" valueReference="60" causality="output" variability="discrete" initial="calculated" description="The tyre touches the road">
      <Boolean/></ScalarVariable>
    <!-- 38 --> <ScalarVariable name="rmsBodyAcceleration" valueReference="70" causality="output" variability="continuous" initial="calculated" description="RMS of a_A since initialization (sampled at communication points, trapezoidal)">
      <Real unit="m/s2"/></ScalarVariable>
    <!-- 39 --> <ScalarVariable name="a_w" valueReference="71" causality="output" variability="continuous" initial="calculated" description="ISO 2631-1 Wk-weighted RMS body acceleration since initialization">
      <Real unit="m/s2"/></ScalarVariable>
    <!-- 40 --> <ScalarVariable name="rmsSuspensionTravel" valueReference="72" causality="output" variability="continuous" initial="calculated" description="RMS suspension travel since initialization">
      <Real unit="m"/></ScalarVariable>
    <!-- 41 --> <ScalarVariable name="rmsDynamicTireLoad" valueReference="73" causality="output" variability="continuous" initial="calculated" description="RMS dynamic tyre force since initialization over the static tyre load (m_A + m_R) g">
      <Real unit="1"/></ScalarVariable>
    <!-- 42 --> <ScalarVariable name="bodyExternal" valueReference="43" causality="parameter" variability="fixed" initial="exact" description="The body is outside this FMU (a corner of a vehicle): y_A, v_A follow the inputs y_B, v_B, F_B is the force on the body corner, m_A only sets the static tyre load; overrides bodyFixed">
      <Boolean start="false"/></ScalarVariable>
    <!-- 43 --> <ScalarVariable name="y_B" valueReference="12" causality="input" variability="continuous" description="With bodyExternal: displacement of the body corner above this wheel, from static equilibrium, positive up (else unused)">
      <Real unit="m" start="0"/></ScalarVariable>
    <!-- 44 --> <ScalarVariable name="v_B" valueReference="13" causality="input" variability="continuous" description="With bodyExternal: velocity of the body corner above this wheel, positive up (else unused)">
      <Real unit="m/s" start="0"/></ScalarVariable>
    <!-- 45 --> <ScalarVariable name="F_B" valueReference="34" causality="output" variability="continuous" initial="calculated" description="Suspension force on the body, positive up: -c_A*(y_A - y_R) - d_A*(v_A - v_R) + F_A plus the bump-stop force (with bodyExternal y_A = y_B, v_A = v_B)">
      <Real unit="N"/></ScalarVariable>
    <!-- 46 --> <ScalarVariable name="wheelLoad" valueReference="35" causality="output" variability="continuous" initial="calculated" description="Total vertical tyre force on the road, static + dynamic: (m_A + m_R)*g + tireForce in contact, 0 while the tyre is off the road (tireLiftOff)">
      <Real unit="N"/></ScalarVariable>
    <!-- 47 --> <ScalarVariable name="F_load" valueReference="44" causality="parameter" variability="fixed" initial="exact" description="Extra static load on the corner (payload, downforce): a constant downward force on the body carried to the tyre; adds to the static tyre load (m_A + m_R)*g, so it shifts lift-off">
      <Real unit="N" start="0" min="0"/></ScalarVariable>
  </ModelVariables>

  <ModelStructure>
    <!-- Generated by `cargo xtask model-structure` from the physics (the rows of A, B, C, D
         in every contact mode and parameter setting; xtask/src/model_structure.rs), and
         `cargo xtask fmu` refuses these lists stale: change the model, then run it. Knowns:
         inputs y_S (9), F_A (10), y_B (43), v_B (44); states y_A (11), y_R (12), v_A (13),
         v_R (14); with bodyExternal the body states follow y_B, v_B, so a dependency on them
         is one on those inputs. -->
    <Outputs>
      <Unknown index="11" dependencies="11 43" dependenciesKind="fixed fixed"/>
      <Unknown index="12" dependencies="12" dependenciesKind="constant"/>
      <Unknown index="13" dependencies="13 44" dependenciesKind="fixed fixed"/>
      <Unknown index="14" dependencies="14" dependenciesKind="constant"/>
      <Unknown index="15" dependencies="10 11 12 13 14" dependenciesKind="tunable discrete discrete tunable tunable"/>
      <Unknown index="16" dependencies="9 10 11 12 13 14 43 44" dependenciesKind="discrete tunable discrete discrete tunable discrete discrete tunable"/>
      <Unknown index="17" dependencies="11 12 43" dependenciesKind="fixed constant fixed"/>
      <Unknown index="18" dependencies="9 12" dependenciesKind="constant constant"/>
      <Unknown index="19" dependencies="9 12 14" dependenciesKind="discrete discrete discrete"/>
      <Unknown index="36" dependencies="9" dependenciesKind="constant"/>
      <Unknown index="37" dependencies="9 12 14" dependenciesKind="dependent dependent dependent"/>
      <Unknown index="38" dependencies=""/>
      <Unknown index="39" dependencies=""/>
      <Unknown index="40" dependencies=""/>
      <Unknown index="41" dependencies=""/>
      <Unknown index="45" dependencies="10 11 12 13 14 43 44" dependenciesKind="constant discrete discrete tunable tunable discrete tunable"/>
      <Unknown index="46" dependencies="9 12 14" dependenciesKind="discrete discrete discrete"/>
    </Outputs>
    <Derivatives>
      <Unknown index="20" dependencies="13" dependenciesKind="fixed"/>
      <Unknown index="21" dependencies="10 11 12 13 14" dependenciesKind="tunable discrete discrete tunable tunable"/>
      <Unknown index="22" dependencies="14" dependenciesKind="constant"/>
      <Unknown index="23" dependencies="9 10 11 12 13 14 43 44" dependenciesKind="discrete tunable discrete discrete tunable discrete discrete tunable"/>
    </Derivatives>
    <!-- InitialUnknowns, written by the same command: in Initialization Mode the knowns are
         the inputs and the parameters (initial="exact"), the states start at equilibrium (0;
         an external body's at y_B, v_B) and the contact mode and the ride metrics are set
         when initialization ends; each unknown depends on the knowns whose change moves it. -->
    <InitialUnknowns>
      <Unknown index="11" dependencies="42 43"/>
      <Unknown index="12" dependencies=""/>
      <Unknown index="13" dependencies="42 44"/>
      <Unknown index="14" dependencies=""/>
      <Unknown index="15" dependencies="1 8 10 42"/>
      <Unknown index="16" dependencies="2 3 4 5 6 9 10 27 28 29 30 31 32 33 34 35 42 43 44"/>
      <Unknown index="17" dependencies="42 43"/>
      <Unknown index="18" dependencies="9 27 28 29 30 31 32 33 34 35"/>
      <Unknown index="19" dependencies="5 6 9 27 28 29 30 31 32 33 34 35"/>
      <Unknown index="20" dependencies=""/>
      <Unknown index="21" dependencies="1 8 10 42"/>
      <Unknown index="22" dependencies=""/>
      <Unknown index="23" dependencies="2 3 4 5 6 9 10 27 28 29 30 31 32 33 34 35 42 43 44"/>
      <Unknown index="36" dependencies="9 27 28 29 30 31 32 33 34 35"/>
      <Unknown index="37" dependencies=""/>
      <Unknown index="38" dependencies=""/>
      <Unknown index="39" dependencies=""/>
      <Unknown index="40" dependencies=""/>
      <Unknown index="41" dependencies=""/>
      <Unknown index="45" dependencies="3 4 10 42 43 44"/>
      <Unknown index="46" dependencies="1 2 5 6 7 9 27 28 29 30 31 32 33 34 35 47"/>
    </InitialUnknowns>
  </ModelStructure>
</fmiModelDescription>
