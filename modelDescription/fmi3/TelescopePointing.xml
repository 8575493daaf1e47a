<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="3.0" modelName="TelescopePointing" instantiationToken="{9eb8d8f5-29e0-5a2e-b915-aff0b2d51125}" description="Modal line-of-sight model of a telescope driven by the shutter's mount loads: LOS jitter over an exposure and the resulting PSF R_EE80 and ellipticity against their budgets. Default modes are illustrative; package it with your finite-element modes (package --chain --structure FILE)" author="shutter-fmu developers" version="0.1.0" license="MIT OR Apache-2.0" generationTool="shutter-fmu 0.1.0" variableNamingConvention="structured">
  <ModelExchange modelIdentifier="TelescopePointing" needsExecutionTool="false" canBeInstantiatedOnlyOncePerProcess="false" canGetAndSetFMUState="true" canSerializeFMUState="true" providesDirectionalDerivatives="false" providesAdjointDerivatives="false" providesPerElementDependencies="false" needsCompletedIntegratorStep="false" providesEvaluateDiscreteStates="false"/>
  <CoSimulation modelIdentifier="TelescopePointing" needsExecutionTool="false" canBeInstantiatedOnlyOncePerProcess="false" canGetAndSetFMUState="true" canSerializeFMUState="true" providesDirectionalDerivatives="false" providesAdjointDerivatives="false" providesPerElementDependencies="false" canHandleVariableCommunicationStepSize="true" maxOutputDerivativeOrder="0" providesIntermediateUpdate="false" mightReturnEarlyFromDoStep="false" hasEventMode="false" providesEvaluateDiscreteStates="false"/>
  <UnitDefinitions>
    <Unit name="1">
      <BaseUnit/>
    </Unit>
    <Unit name="Hz">
      <BaseUnit s="-1"/>
    </Unit>
    <Unit name="N">
      <BaseUnit kg="1" m="1" s="-2"/>
    </Unit>
    <Unit name="N.m">
      <BaseUnit kg="1" m="2" s="-2"/>
    </Unit>
    <Unit name="arcsec">
      <BaseUnit rad="1" factor="0.00000484813681109536"/>
    </Unit>
    <Unit name="arcsec.s">
      <BaseUnit s="1" rad="1" factor="0.00000484813681109536"/>
    </Unit>
    <Unit name="arcsec2">
      <BaseUnit rad="2" factor="0.000000000023504430539097885"/>
    </Unit>
    <Unit name="arcsec2.s">
      <BaseUnit s="1" rad="2" factor="0.000000000023504430539097885"/>
    </Unit>
    <Unit name="s">
      <BaseUnit s="1"/>
    </Unit>
  </UnitDefinitions>
  <LogCategories>
    <Category name="logStatusWarning" description="warnings"/>
    <Category name="logStatusDiscard" description="steps that could not be computed"/>
    <Category name="logStatusError" description="errors: illegal calls, bad arguments and values"/>
    <Category name="logStatusFatal" description="internal faults"/>
    <Category name="logCalls" description="a line for every FMI call (debug)"/>
  </LogCategories>
  <DefaultExperiment startTime="0" stopTime="2.42" stepSize="0.001"/>
  <ModelVariables>
    <Float64 name="time" valueReference="82" description="simulation time" causality="independent" variability="continuous" unit="s"/>
    <Float64 name="Fx" valueReference="0" description="shutter mount load Fx (connect the shutter FMU's output Fx)" causality="input" variability="continuous" unit="N" start="0"/>
    <Float64 name="Fy" valueReference="1" description="shutter mount load Fy (connect the shutter FMU's output Fy)" causality="input" variability="continuous" unit="N" start="0"/>
    <Float64 name="Fz" valueReference="2" description="shutter mount load Fz (connect the shutter FMU's output Fz)" causality="input" variability="continuous" unit="N" start="0"/>
    <Float64 name="Mx" valueReference="3" description="shutter mount load Mx (connect the shutter FMU's output Mx)" causality="input" variability="continuous" unit="N.m" start="0"/>
    <Float64 name="My" valueReference="4" description="shutter mount load My (connect the shutter FMU's output My)" causality="input" variability="continuous" unit="N.m" start="0"/>
    <Float64 name="Mz" valueReference="5" description="shutter mount load Mz (connect the shutter FMU's output Mz)" causality="input" variability="continuous" unit="N.m" start="0"/>
    <Float64 name="los.x" valueReference="6" description="line-of-sight error about x" causality="output" variability="continuous" unit="arcsec"/>
    <Float64 name="los.y" valueReference="7" description="line-of-sight error about y" causality="output" variability="continuous" unit="arcsec"/>
    <Float64 name="jitter.rms_x" valueReference="8" description="RMS of los.x about its mean over the exposure so far" causality="output" variability="continuous" unit="arcsec"/>
    <Float64 name="jitter.rms_y" valueReference="9" description="RMS of los.y about its mean over the exposure so far" causality="output" variability="continuous" unit="arcsec"/>
    <Float64 name="psf.ree80" valueReference="10" description="80 % encircled-energy radius of the optical PSF blurred by the jitter (elliptical Gaussian, exact)" causality="output" variability="continuous" unit="arcsec"/>
    <Float64 name="psf.ellipticity" valueReference="11" description="(a² − b²)/(a² + b²) of the combined PSF second moments" causality="output" variability="continuous" unit="1"/>
    <Boolean name="psf.ree80_ok" valueReference="12" description="psf.ree80 ≤ budget.ree80" causality="output" variability="discrete"/>
    <Boolean name="psf.ellipticity_ok" valueReference="13" description="psf.ellipticity ≤ budget.ellipticity" causality="output" variability="discrete"/>
    <Float64 name="mode[1].frequency" valueReference="14" description="mode 1: natural frequency" causality="parameter" variability="fixed" initial="exact" unit="Hz" min="0.000001" max="100000" start="2"/>
    <Float64 name="mode[1].damping_ratio" valueReference="15" description="mode 1: modal damping ratio (underdamped)" causality="parameter" variability="fixed" initial="exact" unit="1" min="0" max="1" start="0.7"/>
    <Float64 name="mode[1].input_gain_Fx" valueReference="16" description="mode 1: modal force per unit load (b)" causality="parameter" variability="fixed" initial="exact" start="0"/>
    <Float64 name="mode[1].input_gain_Fy" valueReference="17" description="mode 1: modal force per unit load (b)" causality="parameter" variability="fixed" initial="exact" start="0.00001"/>
    <Float64 name="mode[1].input_gain_Fz" valueReference="18" description="mode 1: modal force per unit load (b)" causality="parameter" variability="fixed" initial="exact" start="-0.00001"/>
    <Float64 name="mode[1].input_gain_Mx" valueReference="19" description="mode 1: modal force per unit load (b)" causality="parameter" variability="fixed" initial="exact" start="0"/>
    <Float64 name="mode[1].input_gain_My" valueReference="20" description="mode 1: modal force per unit load (b)" causality="parameter" variability="fixed" initial="exact" start="0.00001"/>
    <Float64 name="mode[1].input_gain_Mz" valueReference="21" description="mode 1: modal force per unit load (b)" causality="parameter" variability="fixed" initial="exact" start="0.00001"/>
    <Float64 name="mode[1].los_gain_x" valueReference="22" description="mode 1: LOS x per unit modal coordinate (C) [arcsec]" causality="parameter" variability="fixed" initial="exact" start="165011.8449976771"/>
    <Float64 name="mode[1].los_gain_y" valueReference="23" description="mode 1: LOS y per unit modal coordinate (C) [arcsec]" causality="parameter" variability="fixed" initial="exact" start="123758.88374825781"/>
    <Float64 name="mode[2].frequency" valueReference="24" description="mode 2: natural frequency" causality="parameter" variability="fixed" initial="exact" unit="Hz" min="0.000001" max="100000" start="45"/>
    <Float64 name="mode[2].damping_ratio" valueReference="25" description="mode 2: modal damping ratio (underdamped)" causality="parameter" variability="fixed" initial="exact" unit="1" min="0" max="1" start="0.01"/>
    <Float64 name="mode[2].input_gain_Fx" valueReference="26" description="mode 2: modal force per unit load (b)" causality="parameter" variability="fixed" initial="exact" start="0"/>
    <Float64 name="mode[2].input_gain_Fy" valueReference="27" description="mode 2: modal force per unit load (b)" causality="parameter" variability="fixed" initial="exact" start="3.197751825952952"/>
    <Float64 name="mode[2].input_gain_Fz" valueReference="28" description="mode 2: modal force per unit load (b)" causality="parameter" variability="fixed" initial="exact" start="4.796627738929428"/>
    <Float64 name="mode[2].input_gain_Mx" valueReference="29" description="mode 2: modal force per unit load (b)" causality="parameter" variability="fixed" initial="exact" start="0"/>
    <Float64 name="mode[2].input_gain_My" valueReference="30" description="mode 2: modal force per unit load (b)" causality="parameter" variability="fixed" initial="exact" start="0"/>
    <Float64 name="mode[2].input_gain_Mz" valueReference="31" description="mode 2: modal force per unit load (b)" causality="parameter" variability="fixed" initial="exact" start="0"/>
    <Float64 name="mode[2].los_gain_x" valueReference="32" description="mode 2: LOS x per unit modal coordinate (C) [arcsec]" causality="parameter" variability="fixed" initial="exact" start="0.6"/>
    <Float64 name="mode[2].los_gain_y" valueReference="33" description="mode 2: LOS y per unit modal coordinate (C) [arcsec]" causality="parameter" variability="fixed" initial="exact" start="0.8"/>
    <Float64 name="mode[3].frequency" valueReference="34" description="mode 3: natural frequency" causality="parameter" variability="fixed" initial="exact" unit="Hz" min="0.000001" max="100000" start="120"/>
    <Float64 name="mode[3].damping_ratio" valueReference="35" description="mode 3: modal damping ratio (underdamped)" causality="parameter" variability="fixed" initial="exact" unit="1" min="0" max="1" start="0.02"/>
    <Float64 name="mode[3].input_gain_Fx" valueReference="36" description="mode 3: modal force per unit load (b)" causality="parameter" variability="fixed" initial="exact" start="0"/>
    <Float64 name="mode[3].input_gain_Fy" valueReference="37" description="mode 3: modal force per unit load (b)" causality="parameter" variability="fixed" initial="exact" start="0"/>
    <Float64 name="mode[3].input_gain_Fz" valueReference="38" description="mode 3: modal force per unit load (b)" causality="parameter" variability="fixed" initial="exact" start="0"/>
    <Float64 name="mode[3].input_gain_Mx" valueReference="39" description="mode 3: modal force per unit load (b)" causality="parameter" variability="fixed" initial="exact" start="0"/>
    <Float64 name="mode[3].input_gain_My" valueReference="40" description="mode 3: modal force per unit load (b)" causality="parameter" variability="fixed" initial="exact" start="142.12230337568673"/>
    <Float64 name="mode[3].input_gain_Mz" valueReference="41" description="mode 3: modal force per unit load (b)" causality="parameter" variability="fixed" initial="exact" start="113.69784270054939"/>
    <Float64 name="mode[3].los_gain_x" valueReference="42" description="mode 3: LOS x per unit modal coordinate (C) [arcsec]" causality="parameter" variability="fixed" initial="exact" start="0.8"/>
    <Float64 name="mode[3].los_gain_y" valueReference="43" description="mode 3: LOS y per unit modal coordinate (C) [arcsec]" causality="parameter" variability="fixed" initial="exact" start="-0.6"/>
    <Float64 name="mode[4].frequency" valueReference="44" description="mode 4: natural frequency" causality="parameter" variability="fixed" initial="exact" unit="Hz" min="0.000001" max="100000" start="300"/>
    <Float64 name="mode[4].damping_ratio" valueReference="45" description="mode 4: modal damping ratio (underdamped)" causality="parameter" variability="fixed" initial="exact" unit="1" min="0" max="1" start="0.02"/>
    <Float64 name="mode[4].input_gain_Fx" valueReference="46" description="mode 4: modal force per unit load (b)" causality="parameter" variability="fixed" initial="exact" start="71.06115168784338"/>
    <Float64 name="mode[4].input_gain_Fy" valueReference="47" description="mode 4: modal force per unit load (b)" causality="parameter" variability="fixed" initial="exact" start="71.06115168784338"/>
    <Float64 name="mode[4].input_gain_Fz" valueReference="48" description="mode 4: modal force per unit load (b)" causality="parameter" variability="fixed" initial="exact" start="71.06115168784338"/>
    <Float64 name="mode[4].input_gain_Mx" valueReference="49" description="mode 4: modal force per unit load (b)" causality="parameter" variability="fixed" initial="exact" start="0"/>
    <Float64 name="mode[4].input_gain_My" valueReference="50" description="mode 4: modal force per unit load (b)" causality="parameter" variability="fixed" initial="exact" start="0"/>
    <Float64 name="mode[4].input_gain_Mz" valueReference="51" description="mode 4: modal force per unit load (b)" causality="parameter" variability="fixed" initial="exact" start="0"/>
    <Float64 name="mode[4].los_gain_x" valueReference="52" description="mode 4: LOS x per unit modal coordinate (C) [arcsec]" causality="parameter" variability="fixed" initial="exact" start="0.7071067811865475"/>
    <Float64 name="mode[4].los_gain_y" valueReference="53" description="mode 4: LOS y per unit modal coordinate (C) [arcsec]" causality="parameter" variability="fixed" initial="exact" start="0.7071067811865475"/>
    <Float64 name="structure.damping_scale" valueReference="54" description="every mode's damping ratio is multiplied by this" causality="parameter" variability="fixed" initial="exact" unit="1" min="0" start="1"/>
    <Float64 name="exposure.start" valueReference="55" description="start of the exposure window" causality="parameter" variability="fixed" initial="exact" unit="s" min="0" start="0"/>
    <Float64 name="exposure.duration" valueReference="56" description="length of the exposure window" causality="parameter" variability="fixed" initial="exact" unit="s" min="0" start="2.42"/>
    <Float64 name="optics.ree80" valueReference="57" description="R_EE80 of the optical PSF alone (circular Gaussian)" causality="parameter" variability="fixed" initial="exact" unit="arcsec" min="0" start="0.15"/>
    <Float64 name="budget.ree80" valueReference="58" description="R_EE80 budget (the survey camera's 0.17 arcsec)" causality="parameter" variability="fixed" initial="exact" unit="arcsec" min="0" start="0.17"/>
    <Float64 name="budget.ellipticity" valueReference="59" description="PSF ellipticity budget (0.15)" causality="parameter" variability="fixed" initial="exact" unit="1" min="0" start="0.15"/>
    <Float64 name="mode[1].eta" valueReference="60" description="mode 1: modal coordinate η (a continuous state)" causality="local" variability="continuous" initial="calculated"/>
    <Float64 name="mode[2].eta" valueReference="61" description="mode 2: modal coordinate η (a continuous state)" causality="local" variability="continuous" initial="calculated"/>
    <Float64 name="mode[3].eta" valueReference="62" description="mode 3: modal coordinate η (a continuous state)" causality="local" variability="continuous" initial="calculated"/>
    <Float64 name="mode[4].eta" valueReference="63" description="mode 4: modal coordinate η (a continuous state)" causality="local" variability="continuous" initial="calculated"/>
    <Float64 name="mode[1].eta_rate" valueReference="64" description="mode 1: modal rate η̇ (a continuous state)" causality="local" variability="continuous" initial="calculated" derivative="60"/>
    <Float64 name="mode[2].eta_rate" valueReference="65" description="mode 2: modal rate η̇ (a continuous state)" causality="local" variability="continuous" initial="calculated" derivative="61"/>
    <Float64 name="mode[3].eta_rate" valueReference="66" description="mode 3: modal rate η̇ (a continuous state)" causality="local" variability="continuous" initial="calculated" derivative="62"/>
    <Float64 name="mode[4].eta_rate" valueReference="67" description="mode 4: modal rate η̇ (a continuous state)" causality="local" variability="continuous" initial="calculated" derivative="63"/>
    <Float64 name="exposure.los_integral_x" valueReference="68" description="time integral of los.x over the exposure window so far (a continuous state; Model Exchange)" causality="local" variability="continuous" initial="calculated" unit="arcsec.s"/>
    <Float64 name="exposure.los_integral_y" valueReference="69" description="time integral of los.y over the exposure window so far (a continuous state; Model Exchange)" causality="local" variability="continuous" initial="calculated" unit="arcsec.s"/>
    <Float64 name="exposure.los_square_integral_xx" valueReference="70" description="time integral of los.x² over the exposure window so far (a continuous state; Model Exchange)" causality="local" variability="continuous" initial="calculated" unit="arcsec2.s"/>
    <Float64 name="exposure.los_square_integral_xy" valueReference="71" description="time integral of los.x·los.y over the exposure window so far (a continuous state; Model Exchange)" causality="local" variability="continuous" initial="calculated" unit="arcsec2.s"/>
    <Float64 name="exposure.los_square_integral_yy" valueReference="72" description="time integral of los.y² over the exposure window so far (a continuous state; Model Exchange)" causality="local" variability="continuous" initial="calculated" unit="arcsec2.s"/>
    <Float64 name="der(mode[1].eta_rate)" valueReference="73" description="mode 1: modal acceleration η̈" causality="local" variability="continuous" initial="calculated" derivative="64"/>
    <Float64 name="der(mode[2].eta_rate)" valueReference="74" description="mode 2: modal acceleration η̈" causality="local" variability="continuous" initial="calculated" derivative="65"/>
    <Float64 name="der(mode[3].eta_rate)" valueReference="75" description="mode 3: modal acceleration η̈" causality="local" variability="continuous" initial="calculated" derivative="66"/>
    <Float64 name="der(mode[4].eta_rate)" valueReference="76" description="mode 4: modal acceleration η̈" causality="local" variability="continuous" initial="calculated" derivative="67"/>
    <Float64 name="der(exposure.los_integral_x)" valueReference="77" description="los.x inside the exposure window, 0 outside" causality="local" variability="continuous" initial="calculated" unit="arcsec" derivative="68"/>
    <Float64 name="der(exposure.los_integral_y)" valueReference="78" description="los.y inside the exposure window, 0 outside" causality="local" variability="continuous" initial="calculated" unit="arcsec" derivative="69"/>
    <Float64 name="der(exposure.los_square_integral_xx)" valueReference="79" description="los.x² inside the exposure window, 0 outside" causality="local" variability="continuous" initial="calculated" unit="arcsec2" derivative="70"/>
    <Float64 name="der(exposure.los_square_integral_xy)" valueReference="80" description="los.x·los.y inside the exposure window, 0 outside" causality="local" variability="continuous" initial="calculated" unit="arcsec2" derivative="71"/>
    <Float64 name="der(exposure.los_square_integral_yy)" valueReference="81" description="los.y² inside the exposure window, 0 outside" causality="local" variability="continuous" initial="calculated" unit="arcsec2" derivative="72"/>
  </ModelVariables>
  <ModelStructure>
    <Output valueReference="6"/>
    <Output valueReference="7"/>
    <Output valueReference="8"/>
    <Output valueReference="9"/>
    <Output valueReference="10"/>
    <Output valueReference="11"/>
    <Output valueReference="12"/>
    <Output valueReference="13"/>
    <ContinuousStateDerivative valueReference="64"/>
    <ContinuousStateDerivative valueReference="65"/>
    <ContinuousStateDerivative valueReference="66"/>
    <ContinuousStateDerivative valueReference="67"/>
    <ContinuousStateDerivative valueReference="73"/>
    <ContinuousStateDerivative valueReference="74"/>
    <ContinuousStateDerivative valueReference="75"/>
    <ContinuousStateDerivative valueReference="76"/>
    <ContinuousStateDerivative valueReference="77"/>
    <ContinuousStateDerivative valueReference="78"/>
    <ContinuousStateDerivative valueReference="79"/>
    <ContinuousStateDerivative valueReference="80"/>
    <ContinuousStateDerivative valueReference="81"/>
    <InitialUnknown valueReference="6"/>
    <InitialUnknown valueReference="7"/>
    <InitialUnknown valueReference="8"/>
    <InitialUnknown valueReference="9"/>
    <InitialUnknown valueReference="10"/>
    <InitialUnknown valueReference="11"/>
    <InitialUnknown valueReference="12"/>
    <InitialUnknown valueReference="13"/>
    <InitialUnknown valueReference="60"/>
    <InitialUnknown valueReference="61"/>
    <InitialUnknown valueReference="62"/>
    <InitialUnknown valueReference="63"/>
    <InitialUnknown valueReference="64"/>
    <InitialUnknown valueReference="65"/>
    <InitialUnknown valueReference="66"/>
    <InitialUnknown valueReference="67"/>
    <InitialUnknown valueReference="68"/>
    <InitialUnknown valueReference="69"/>
    <InitialUnknown valueReference="70"/>
    <InitialUnknown valueReference="71"/>
    <InitialUnknown valueReference="72"/>
    <InitialUnknown valueReference="73"/>
    <InitialUnknown valueReference="74"/>
    <InitialUnknown valueReference="75"/>
    <InitialUnknown valueReference="76"/>
    <InitialUnknown valueReference="77"/>
    <InitialUnknown valueReference="78"/>
    <InitialUnknown valueReference="79"/>
    <InitialUnknown valueReference="80"/>
    <InitialUnknown valueReference="81"/>
  </ModelStructure>
</fmiModelDescription>
