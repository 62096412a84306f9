<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="3.0" modelName="Lag3" instantiationToken="{6c1e0f9a-lag3-levelsim-test}" description="first-order lag dx/dt = (u - x) / tau, exact for u held over each step (a test FMU)" generationTool="levelsim tests/fmus/lag3-c" variableNamingConvention="flat">
  <CoSimulation modelIdentifier="Lag3" canHandleVariableCommunicationStepSize="true" canGetAndSetFMUState="false" canSerializeFMUState="false" hasEventMode="false"/>
  <UnitDefinitions>
    <Unit name="s"><BaseUnit s="1"/></Unit>
  </UnitDefinitions>
  <DefaultExperiment startTime="0" stopTime="2" stepSize="0.01"/>
  <ModelVariables>
    <Float64 name="time" valueReference="0" causality="independent" variability="continuous" description="simulation time"/>
    <Float64 name="u" valueReference="1" causality="input" variability="continuous" start="0" description="input"/>
    <Float64 name="tau" valueReference="2" causality="parameter" variability="fixed" start="0.5" unit="s" min="1e-06" description="time constant"/>
    <Float64 name="x0" valueReference="3" causality="parameter" variability="fixed" start="0" description="x at the start"/>
    <Float64 name="x" valueReference="4" causality="output" variability="continuous" initial="calculated" description="the lagged input"/>
    <UInt32 name="n" valueReference="5" causality="output" variability="discrete" initial="calculated" description="steps done"/>
    <Float32 name="x32" valueReference="6" causality="output" variability="continuous" initial="calculated" description="x as a Float32"/>
  </ModelVariables>
  <ModelStructure>
    <Output valueReference="4"/>
    <Output valueReference="5"/>
    <Output valueReference="6"/>
    <InitialUnknown valueReference="4"/>
    <InitialUnknown valueReference="5"/>
    <InitialUnknown valueReference="6"/>
  </ModelStructure>
</fmiModelDescription>
