<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="2.0" modelName="KeepsCallbacks" guid="{6a1d1f0e-keeps-callbacks}" generationTool="runner tests (C)" numberOfEventIndicators="0">
  <CoSimulation modelIdentifier="KeepsCallbacks" canHandleVariableCommunicationStepSize="true"/>
  <ModelVariables>
    <ScalarVariable name="y" valueReference="0" causality="output" variability="continuous" initial="exact" description="time at the end of the last step"><Real start="0"/></ScalarVariable>
    <ScalarVariable name="fail_at" valueReference="1" causality="parameter" variability="fixed" description="fmi2DoStep fails from this communication point on"><Real start="1e300"/></ScalarVariable>
  </ModelVariables>
  <ModelStructure>
    <Outputs><Unknown index="1" dependencies=""/></Outputs>
  </ModelStructure>
</fmiModelDescription>
