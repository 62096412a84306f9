<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="3.0" modelName="Ramp3" instantiationToken="{ramp3-levelsim-test}" description="y[k] = (k + 1) t, sized by the structural parameter n; stops itself at stop_at (a test FMU)" generationTool="levelsim tests/fmus/lag3-c" variableNamingConvention="flat">
  <CoSimulation modelIdentifier="Ramp3" canHandleVariableCommunicationStepSize="true" hasEventMode="false"/>
  <DefaultExperiment startTime="0" stopTime="1" stepSize="0.1"/>
  <ModelVariables>
    <Float64 name="time" valueReference="0" causality="independent" variability="continuous"/>
    <UInt64 name="n" valueReference="1" causality="structuralParameter" variability="fixed" start="3" min="0" max="8" description="length of y"/>
    <Float64 name="stop_at" valueReference="2" causality="parameter" variability="fixed" start="0.35" description="the FMU asks to stop at the first step reaching this time"/>
    <Float64 name="y" valueReference="3" causality="output" variability="continuous" initial="calculated" description="(k + 1) * time">
      <Dimension valueReference="1"/>
    </Float64>
    <Int32 name="steps" valueReference="4" causality="output" variability="discrete" initial="calculated" description="steps done"/>
    <Boolean name="flags" valueReference="5" causality="output" variability="discrete" initial="calculated" description="[steps odd, time >= 0.25]">
      <Dimension start="2"/>
    </Boolean>
  </ModelVariables>
  <ModelStructure>
    <Output valueReference="3"/>
    <Output valueReference="4"/>
    <Output valueReference="5"/>
    <InitialUnknown valueReference="3"/>
    <InitialUnknown valueReference="4"/>
    <InitialUnknown valueReference="5"/>
  </ModelStructure>
</fmiModelDescription>
