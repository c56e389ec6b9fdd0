<?xml version="1.0" encoding="UTF-8"?>
<!-- The description of LinearExchange (model.c); {Y_DEPENDENCIES} is filled in by the
     test's build: "1" (y of the state alone) or "1 3" (of the state and the input u). -->
<fmiModelDescription fmiVersion="2.0" modelName="LinearExchange" guid="{7d2e9c41-linear-exchange-0001}"
  description="A test FMU in C, model exchange only: der(x) = a x + b u + g level, y = c x + d u + e level, a time event, a step event"
  generationTool="heli-cosim tests (hand-written C)" variableNamingConvention="structured"
  numberOfEventIndicators="0">
  <ModelExchange modelIdentifier="LinearExchange" completedIntegratorStepNotNeeded="false"/>
  <DefaultExperiment startTime="0" stopTime="1"/>
  <ModelVariables>
    <ScalarVariable name="x" valueReference="0" causality="output" variability="continuous" initial="calculated" description="the continuous state (x0 at the start)">
      <Real/>
    </ScalarVariable>
    <ScalarVariable name="der(x)" valueReference="1" causality="local" variability="continuous" initial="calculated" description="a x + b u + g level">
      <Real derivative="1"/>
    </ScalarVariable>
    <ScalarVariable name="u" valueReference="2" causality="input" variability="continuous" description="the input">
      <Real start="0"/>
    </ScalarVariable>
    <ScalarVariable name="y" valueReference="3" causality="output" variability="continuous" initial="calculated" description="c x + d u + e level">
      <Real/>
    </ScalarVariable>
    <ScalarVariable name="a" valueReference="4" causality="parameter" variability="fixed" initial="exact" description="der(x) = a x + b u + g level">
      <Real start="-1.0"/>
    </ScalarVariable>
    <ScalarVariable name="b" valueReference="5" causality="parameter" variability="fixed" initial="exact" description="the input's gain in der(x)">
      <Real start="1.0"/>
    </ScalarVariable>
    <ScalarVariable name="c" valueReference="6" causality="parameter" variability="fixed" initial="exact" description="the state's gain in y">
      <Real start="1.0"/>
    </ScalarVariable>
    <ScalarVariable name="d" valueReference="7" causality="parameter" variability="fixed" initial="exact" description="the input's gain in y (direct feedthrough)">
      <Real start="0.0"/>
    </ScalarVariable>
    <ScalarVariable name="g" valueReference="8" causality="parameter" variability="fixed" initial="exact" description="the level's gain in der(x)">
      <Real start="0.0"/>
    </ScalarVariable>
    <ScalarVariable name="e" valueReference="9" causality="parameter" variability="fixed" initial="exact" description="the level's gain in y">
      <Real start="0.0"/>
    </ScalarVariable>
    <ScalarVariable name="x0" valueReference="10" causality="parameter" variability="fixed" initial="exact" description="x at the start and after a reset">
      <Real start="0.0"/>
    </ScalarVariable>
    <ScalarVariable name="level0" valueReference="11" causality="parameter" variability="fixed" initial="exact" description="the level before t_switch">
      <Real start="0.0"/>
    </ScalarVariable>
    <ScalarVariable name="level1" valueReference="12" causality="parameter" variability="fixed" initial="exact" description="the level from t_switch on">
      <Real start="0.0"/>
    </ScalarVariable>
    <ScalarVariable name="t_switch" valueReference="13" causality="parameter" variability="fixed" initial="exact" description="the time event">
      <Real start="1e308"/>
    </ScalarVariable>
    <ScalarVariable name="reset_above" valueReference="14" causality="parameter" variability="fixed" initial="exact" description="a completed integrator step with x above it asks for an event, which resets x to x0">
      <Real start="1e308"/>
    </ScalarVariable>
    <ScalarVariable name="evaluations" valueReference="15" causality="output" variability="continuous" initial="calculated" description="calls of fmi2GetDerivatives so far">
      <Real/>
    </ScalarVariable>
    <ScalarVariable name="level" valueReference="16" causality="local" variability="discrete" initial="calculated" description="level0 before t_switch, level1 from it on">
      <Real/>
    </ScalarVariable>
    <ScalarVariable name="period" valueReference="17" causality="parameter" variability="fixed" initial="exact" description="from t_switch on a square wave of this period (level1, then level0); 0: level1 for ever">
      <Real start="0"/>
    </ScalarVariable>
  </ModelVariables>
  <ModelStructure>
    <Outputs>
      <Unknown index="1" dependencies=""/>
      <Unknown index="4" dependencies="{Y_DEPENDENCIES}"/>
      <Unknown index="16" dependencies=""/>
    </Outputs>
    <Derivatives>
      <Unknown index="2" dependencies="1 3"/>
    </Derivatives>
    <InitialUnknowns>
      <Unknown index="1"/>
      <Unknown index="2"/>
      <Unknown index="4"/>
      <Unknown index="16"/>
    </InitialUnknowns>
  </ModelStructure>
</fmiModelDescription>
