<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription
  fmiVersion="3.0"
  modelName="MissionReference3"
  description="Mission references of Liu, Xi, Zhong 2014, Section 5, as a hand-written FMI 3.0 co-simulation FMU in C"
  instantiationToken="{3c1a6f5e-2b7d-4e0a-9f3b-7d2e8a4c6b10}"
  generationTool="hand-written (heli-cosim tests)"
  variableNamingConvention="flat">
  <CoSimulation modelIdentifier="MissionReference3" canHandleVariableCommunicationStepSize="true"
    canBeInstantiatedOnlyOncePerProcess="false" providesIntermediateUpdate="false"
    hasEventMode="false" canReturnEarlyAfterIntermediateUpdate="false"
    canGetAndSetFMUState="true"/>
  <UnitDefinitions>
    <Unit name="rad"><BaseUnit rad="1"/></Unit>
    <Unit name="rad/s"><BaseUnit s="-1" rad="1"/></Unit>
    <Unit name="s"><BaseUnit s="1"/></Unit>
  </UnitDefinitions>
  <DefaultExperiment startTime="0" stopTime="200" stepSize="0.01"/>
  <ModelVariables>
    <Float64 name="time" valueReference="0" causality="independent" variability="continuous" description="simulation time"/>
    <Int32 name="mission" valueReference="1" causality="parameter" variability="fixed" start="1" description="mission code: 0 hover, 1 square wave"/>
    <Float64 name="amplitude_e" valueReference="2" causality="parameter" variability="fixed" unit="rad" start="0.3490658503988659" description="square wave amplitude of the elevation reference"/>
    <Float64 name="amplitude_t" valueReference="3" causality="parameter" variability="fixed" unit="rad" start="0.3490658503988659" description="square wave amplitude of the travel reference"/>
    <Float64 name="period" valueReference="4" causality="parameter" variability="fixed" unit="s" start="100.0" description="square wave period"/>
    <Float64 name="tau" valueReference="5" causality="parameter" variability="fixed" unit="s" start="3.0" description="time constant of the reference filter 1/(tau s + 1)^2"/>
    <Float64 name="elevation_ref" valueReference="6" causality="output" variability="continuous" unit="rad" description="elevation reference"/>
    <Float64 name="elevation_ref_dot" valueReference="7" causality="output" variability="continuous" unit="rad/s" description="rate of the elevation reference"/>
    <Float64 name="travel_ref" valueReference="8" causality="output" variability="continuous" unit="rad" description="travel reference"/>
    <Float64 name="travel_ref_dot" valueReference="9" causality="output" variability="continuous" unit="rad/s" description="rate of the travel reference"/>
    <!--TEST-VARIABLES-->
  </ModelVariables>
  <ModelStructure>
    <Output valueReference="6" dependencies=""/>
    <Output valueReference="7" dependencies=""/>
    <Output valueReference="8" dependencies=""/>
    <Output valueReference="9" dependencies=""/>
    <InitialUnknown valueReference="6"/>
    <InitialUnknown valueReference="7"/>
    <InitialUnknown valueReference="8"/>
    <InitialUnknown valueReference="9"/>
  </ModelStructure>
</fmiModelDescription>
