<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="3.0" modelName="Relay64" instantiationToken="{relay64-levelsim-test}" description="y = u + k after step k (Int64), yy = uu (UInt64) (a test FMU)" generationTool="levelsim tests/fmus/lag3-c" variableNamingConvention="flat">
  <CoSimulation modelIdentifier="Relay64" canHandleVariableCommunicationStepSize="true" hasEventMode="false"/>
  <DefaultExperiment startTime="0" stopTime="0.3" stepSize="0.1"/>
  <ModelVariables>
    <Float64 name="time" valueReference="0" causality="independent" variability="continuous"/>
    <Int64 name="u" valueReference="1" causality="input" variability="discrete" start="0"/>
    <Int64 name="y" valueReference="2" causality="output" variability="discrete" initial="calculated" description="u + the steps done"/>
    <UInt64 name="uu" valueReference="3" causality="input" variability="discrete" start="0"/>
    <UInt64 name="yy" valueReference="4" causality="output" variability="discrete" initial="calculated" description="uu after the step"/>
  </ModelVariables>
  <ModelStructure>
    <Output valueReference="2" dependencies=""/>
    <Output valueReference="4" dependencies=""/>
    <InitialUnknown valueReference="2" dependencies="1"/>
    <InitialUnknown valueReference="4" dependencies="3"/>
  </ModelStructure>
</fmiModelDescription>
