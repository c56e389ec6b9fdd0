<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="2.0" modelName="TypedSource" guid="{5c1f3e2a-typed-source-0001}"
  description="A test FMU in C with Integer, Enumeration, Boolean, String and Real variables"
  generationTool="heli-cosim tests (hand-written C)" variableNamingConvention="flat"
  numberOfEventIndicators="0">
  <CoSimulation modelIdentifier="TypedSource" canHandleVariableCommunicationStepSize="true"/>
  <TypeDefinitions>
    <SimpleType name="Phase">
      <Enumeration>
        <Item name="rising" value="1"/>
        <Item name="holding" value="2"/>
        <Item name="falling" value="3"/>
      </Enumeration>
    </SimpleType>
  </TypeDefinitions>
  <DefaultExperiment startTime="0" stopTime="1" stepSize="0.01"/>
  <ModelVariables>
    <ScalarVariable name="steps" valueReference="0" causality="output" variability="discrete" initial="exact" description="steps taken plus offset">
      <Integer start="0"/>
    </ScalarVariable>
    <ScalarVariable name="phase" valueReference="1" causality="output" variability="discrete" initial="exact" description="cycles rising, holding, falling">
      <Enumeration declaredType="Phase" start="1"/>
    </ScalarVariable>
    <ScalarVariable name="high" valueReference="2" causality="output" variability="discrete" initial="exact" description="steps mod 4 >= 2">
      <Boolean start="false"/>
    </ScalarVariable>
    <ScalarVariable name="label" valueReference="3" causality="output" variability="discrete" initial="exact" description="s followed by steps">
      <String start="s0"/>
    </ScalarVariable>
    <ScalarVariable name="x" valueReference="4" causality="output" variability="continuous" initial="exact" description="time plus level">
      <Real start="0.5"/>
    </ScalarVariable>
    <ScalarVariable name="offset" valueReference="5" causality="input" variability="discrete" description="added to steps">
      <Integer start="0"/>
    </ScalarVariable>
    <ScalarVariable name="level" valueReference="6" causality="input" variability="continuous" description="added to time">
      <Real start="0.5"/>
    </ScalarVariable>
  </ModelVariables>
  <ModelStructure>
    <Outputs>
      <Unknown index="1" dependencies=""/>
      <Unknown index="2" dependencies=""/>
      <Unknown index="3" dependencies=""/>
      <Unknown index="4" dependencies=""/>
      <Unknown index="5" dependencies=""/>
    </Outputs>
  </ModelStructure>
</fmiModelDescription>
