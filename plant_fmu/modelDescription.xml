<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription
  fmiVersion="2.0"
  modelName="TwoLinkArm"
  guid="{f9e71f36-4ac6-4073-813e-a0090be0a26e}"
  description="Two-link planar manipulator in the vertical plane: M(q) qdd + C(q, qd) qd + G(q) = kappa u - b qd"
  generationTool="fmu-ctrl plant_fmu (hand-written)"
  variableNamingConvention="structured"
  numberOfEventIndicators="0">

  <ModelExchange
    modelIdentifier="TwoLinkArm"
    completedIntegratorStepNotNeeded="true"
    canNotUseMemoryManagementFunctions="false"
    canGetAndSetFMUstate="false"
    canSerializeFMUstate="false"
    providesDirectionalDerivative="false">
    <SourceFiles>
      <File name="fmi2_glue.c"/>
      <File name="model.c"/>
    </SourceFiles>
  </ModelExchange>

  <UnitDefinitions>
    <Unit name="rad"><BaseUnit rad="1"/><DisplayUnit name="deg" factor="57.29577951308232"/></Unit>
    <Unit name="rad/s"><BaseUnit s="-1" rad="1"/><DisplayUnit name="deg/s" factor="57.29577951308232"/></Unit>
    <Unit name="rad/s2"><BaseUnit s="-2" rad="1"/></Unit>
    <Unit name="N.m"><BaseUnit kg="1" m="2" s="-2"/></Unit>
    <Unit name="N.m.s/rad"><BaseUnit kg="1" m="2" s="-1" rad="-1"/></Unit>
    <Unit name="kg"><BaseUnit kg="1"/></Unit>
    <Unit name="m"><BaseUnit m="1"/></Unit>
    <Unit name="kg.m2"><BaseUnit kg="1" m="2"/></Unit>
    <Unit name="m/s2"><BaseUnit m="1" s="-2"/></Unit>
    <Unit name="J"><BaseUnit kg="1" m="2" s="-2"/></Unit>
  </UnitDefinitions>

  <TypeDefinitions>
    <SimpleType name="Angle"><Real quantity="Angle" unit="rad" displayUnit="deg"/></SimpleType>
    <SimpleType name="AngularVelocity"><Real quantity="AngularVelocity" unit="rad/s" displayUnit="deg/s"/></SimpleType>
    <SimpleType name="AngularAcceleration"><Real quantity="AngularAcceleration" unit="rad/s2"/></SimpleType>
    <SimpleType name="Torque"><Real quantity="Torque" unit="N.m"/></SimpleType>
    <SimpleType name="RotationalDampingConstant"><Real quantity="RotationalDampingConstant" unit="N.m.s/rad"/></SimpleType>
    <SimpleType name="Mass"><Real quantity="Mass" unit="kg" min="0"/></SimpleType>
    <SimpleType name="Length"><Real quantity="Length" unit="m" min="0"/></SimpleType>
    <SimpleType name="Inertia"><Real quantity="MomentOfInertia" unit="kg.m2" min="0"/></SimpleType>
    <SimpleType name="Acceleration"><Real quantity="Acceleration" unit="m/s2"/></SimpleType>
    <SimpleType name="Energy"><Real quantity="Energy" unit="J"/></SimpleType>
  </TypeDefinitions>

  <LogCategories>
    <Category name="logStatusError" description="Errors: illegal calls, bad arguments, failed evaluation (always logged)"/>
    <Category name="logCalls" description="Trace of every FMI call"/>
  </LogCategories>

  <DefaultExperiment startTime="0" stopTime="10" tolerance="1e-10" stepSize="0.02"/>

  <ModelVariables>
    <!-- index 1..2: controller command; tau = kappa u -->
    <ScalarVariable name="u[1]" valueReference="0" description="control command, joint 1" causality="input" variability="continuous">
      <Real declaredType="Torque" start="0"/>
    </ScalarVariable>
    <ScalarVariable name="u[2]" valueReference="1" description="control command, joint 2" causality="input" variability="continuous">
      <Real declaredType="Torque" start="0"/>
    </ScalarVariable>
    <!-- index 3..6: continuous states, also outputs; initial values from q0, qd0 -->
    <ScalarVariable name="q[1]" valueReference="2" description="angle of link 1 from the horizontal" causality="output" variability="continuous" initial="calculated">
      <Real declaredType="Angle"/>
    </ScalarVariable>
    <ScalarVariable name="q[2]" valueReference="3" description="angle of link 2 relative to link 1" causality="output" variability="continuous" initial="calculated">
      <Real declaredType="Angle"/>
    </ScalarVariable>
    <ScalarVariable name="qd[1]" valueReference="4" description="angular velocity of joint 1" causality="output" variability="continuous" initial="calculated">
      <Real declaredType="AngularVelocity"/>
    </ScalarVariable>
    <ScalarVariable name="qd[2]" valueReference="5" description="angular velocity of joint 2" causality="output" variability="continuous" initial="calculated">
      <Real declaredType="AngularVelocity"/>
    </ScalarVariable>
    <!-- index 7..10: state derivatives -->
    <ScalarVariable name="der(q[1])" valueReference="6" causality="local" variability="continuous" initial="calculated">
      <Real declaredType="AngularVelocity" derivative="3"/>
    </ScalarVariable>
    <ScalarVariable name="der(q[2])" valueReference="7" causality="local" variability="continuous" initial="calculated">
      <Real declaredType="AngularVelocity" derivative="4"/>
    </ScalarVariable>
    <ScalarVariable name="der(qd[1])" valueReference="8" causality="local" variability="continuous" initial="calculated">
      <Real declaredType="AngularAcceleration" derivative="5"/>
    </ScalarVariable>
    <ScalarVariable name="der(qd[2])" valueReference="9" causality="local" variability="continuous" initial="calculated">
      <Real declaredType="AngularAcceleration" derivative="6"/>
    </ScalarVariable>
    <!-- index 11..13: outputs -->
    <ScalarVariable name="tau[1]" valueReference="10" description="actuator torque (kappa u)[1], friction not included" causality="output" variability="continuous" initial="calculated">
      <Real declaredType="Torque"/>
    </ScalarVariable>
    <ScalarVariable name="tau[2]" valueReference="11" description="actuator torque (kappa u)[2], friction not included" causality="output" variability="continuous" initial="calculated">
      <Real declaredType="Torque"/>
    </ScalarVariable>
    <ScalarVariable name="energy" valueReference="12" description="kinetic plus potential energy; V = 0 at q = 0" causality="output" variability="continuous" initial="calculated">
      <Real declaredType="Energy"/>
    </ScalarVariable>
    <!-- index 14..32: parameters -->
    <ScalarVariable name="m1" valueReference="13" description="mass of link 1" causality="parameter" variability="fixed" initial="exact">
      <Real declaredType="Mass" start="5"/>
    </ScalarVariable>
    <ScalarVariable name="m2" valueReference="14" description="mass of link 2" causality="parameter" variability="fixed" initial="exact">
      <Real declaredType="Mass" start="2"/>
    </ScalarVariable>
    <ScalarVariable name="l1" valueReference="15" description="length of link 1" causality="parameter" variability="fixed" initial="exact">
      <Real declaredType="Length" start="1"/>
    </ScalarVariable>
    <ScalarVariable name="l2" valueReference="16" description="length of link 2 (the dynamics use lc2 and I2 only)" causality="parameter" variability="fixed" initial="exact">
      <Real declaredType="Length" start="0.75"/>
    </ScalarVariable>
    <ScalarVariable name="lc1" valueReference="17" description="joint 1 to centre of mass of link 1" causality="parameter" variability="fixed" initial="exact">
      <Real declaredType="Length" start="0.5"/>
    </ScalarVariable>
    <ScalarVariable name="lc2" valueReference="18" description="joint 2 to centre of mass of link 2" causality="parameter" variability="fixed" initial="exact">
      <Real declaredType="Length" start="0.375"/>
    </ScalarVariable>
    <ScalarVariable name="I1" valueReference="19" description="moment of inertia of link 1 about joint 1" causality="parameter" variability="fixed" initial="exact">
      <Real declaredType="Inertia" start="1.66"/>
    </ScalarVariable>
    <ScalarVariable name="I2" valueReference="20" description="moment of inertia of link 2 about joint 2" causality="parameter" variability="fixed" initial="exact">
      <Real declaredType="Inertia" start="0.37"/>
    </ScalarVariable>
    <ScalarVariable name="g" valueReference="21" description="gravitational acceleration" causality="parameter" variability="fixed" initial="exact">
      <Real declaredType="Acceleration" start="9.81"/>
    </ScalarVariable>
    <ScalarVariable name="kappa[1,1]" valueReference="22" description="control direction, tau = kappa u" causality="parameter" variability="fixed" initial="exact">
      <Real start="1"/>
    </ScalarVariable>
    <ScalarVariable name="kappa[1,2]" valueReference="23" description="control direction, tau = kappa u" causality="parameter" variability="fixed" initial="exact">
      <Real start="0"/>
    </ScalarVariable>
    <ScalarVariable name="kappa[2,1]" valueReference="24" description="control direction, tau = kappa u" causality="parameter" variability="fixed" initial="exact">
      <Real start="0"/>
    </ScalarVariable>
    <ScalarVariable name="kappa[2,2]" valueReference="25" description="control direction, tau = kappa u" causality="parameter" variability="fixed" initial="exact">
      <Real start="1"/>
    </ScalarVariable>
    <ScalarVariable name="b[1]" valueReference="26" description="viscous friction of joint 1" causality="parameter" variability="fixed" initial="exact">
      <Real declaredType="RotationalDampingConstant" start="0"/>
    </ScalarVariable>
    <ScalarVariable name="b[2]" valueReference="27" description="viscous friction of joint 2" causality="parameter" variability="fixed" initial="exact">
      <Real declaredType="RotationalDampingConstant" start="0"/>
    </ScalarVariable>
    <ScalarVariable name="q0[1]" valueReference="28" description="initial value of q[1]" causality="parameter" variability="fixed" initial="exact">
      <Real declaredType="Angle" start="1.5707963267948966"/>
    </ScalarVariable>
    <ScalarVariable name="q0[2]" valueReference="29" description="initial value of q[2]" causality="parameter" variability="fixed" initial="exact">
      <Real declaredType="Angle" start="-1.5707963267948966"/>
    </ScalarVariable>
    <ScalarVariable name="qd0[1]" valueReference="30" description="initial value of qd[1]" causality="parameter" variability="fixed" initial="exact">
      <Real declaredType="AngularVelocity" start="0"/>
    </ScalarVariable>
    <ScalarVariable name="qd0[2]" valueReference="31" description="initial value of qd[2]" causality="parameter" variability="fixed" initial="exact">
      <Real declaredType="AngularVelocity" start="0"/>
    </ScalarVariable>
  </ModelVariables>

  <!-- Indices are 1-based positions in ModelVariables (index = valueReference + 1).
       A state that is itself an output lists no dependencies, as in the
       Reference-FMUs. -->
  <ModelStructure>
    <Outputs>
      <Unknown index="3" dependencies=""/>
      <Unknown index="4" dependencies=""/>
      <Unknown index="5" dependencies=""/>
      <Unknown index="6" dependencies=""/>
      <Unknown index="11" dependencies="1 2" dependenciesKind="fixed fixed"/>
      <Unknown index="12" dependencies="1 2" dependenciesKind="fixed fixed"/>
      <Unknown index="13" dependencies="3 4 5 6" dependenciesKind="dependent dependent dependent dependent"/>
    </Outputs>
    <Derivatives>
      <Unknown index="7" dependencies="5" dependenciesKind="constant"/>
      <Unknown index="8" dependencies="6" dependenciesKind="constant"/>
      <Unknown index="9" dependencies="1 2 3 4 5 6" dependenciesKind="dependent dependent dependent dependent dependent dependent"/>
      <Unknown index="10" dependencies="1 2 3 4 5 6" dependenciesKind="dependent dependent dependent dependent dependent dependent"/>
    </Derivatives>
    <InitialUnknowns>
      <Unknown index="3" dependencies="29"/>
      <Unknown index="4" dependencies="30"/>
      <Unknown index="5" dependencies="31"/>
      <Unknown index="6" dependencies="32"/>
      <Unknown index="7" dependencies="31"/>
      <Unknown index="8" dependencies="32"/>
      <Unknown index="9" dependencies="1 2 14 15 16 18 19 20 21 22 23 24 25 26 27 28 29 30 31 32"/>
      <Unknown index="10" dependencies="1 2 14 15 16 18 19 20 21 22 23 24 25 26 27 28 29 30 31 32"/>
      <Unknown index="11" dependencies="1 2 23 24"/>
      <Unknown index="12" dependencies="1 2 25 26"/>
      <Unknown index="13" dependencies="14 15 16 18 19 20 21 22 29 30 31 32"/>
    </InitialUnknowns>
  </ModelStructure>

</fmiModelDescription>
