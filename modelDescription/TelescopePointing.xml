<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="2.0" modelName="TelescopePointing" guid="{9eb8d8f5-29e0-5a2e-b915-aff0b2d51125}" description="Modal line-of-sight model of a telescope driven by the shutter's mount loads: LOS jitter over an exposure and the resulting PSF R_EE80 and ellipticity against their budgets. Default modes are illustrative; package it with your finite-element modes (package --chain --structure FILE)" author="shutter-fmu developers" version="0.1.0" license="MIT OR Apache-2.0" generationTool="shutter-fmu 0.1.0" variableNamingConvention="structured" numberOfEventIndicators="0">
  <ModelExchange modelIdentifier="TelescopePointing" needsExecutionTool="false" completedIntegratorStepNotNeeded="true" canBeInstantiatedOnlyOncePerProcess="false" canNotUseMemoryManagementFunctions="true" canGetAndSetFMUstate="true" canSerializeFMUstate="true" providesDirectionalDerivative="false"/>
  <CoSimulation modelIdentifier="TelescopePointing" needsExecutionTool="false" canHandleVariableCommunicationStepSize="true" canInterpolateInputs="true" maxOutputDerivativeOrder="0" canRunAsynchronuously="false" canBeInstantiatedOnlyOncePerProcess="false" canNotUseMemoryManagementFunctions="true" canGetAndSetFMUstate="true" canSerializeFMUstate="true" providesDirectionalDerivative="false"/>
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
    <ScalarVariable name="Fx" valueReference="0" description="shutter mount load Fx (connect the shutter FMU's output Fx)" causality="input" variability="continuous">
      <Real unit="N" start="0"/>
    </ScalarVariable>
    <ScalarVariable name="Fy" valueReference="1" description="shutter mount load Fy (connect the shutter FMU's output Fy)" causality="input" variability="continuous">
      <Real unit="N" start="0"/>
    </ScalarVariable>
    <ScalarVariable name="Fz" valueReference="2" description="shutter mount load Fz (connect the shutter FMU's output Fz)" causality="input" variability="continuous">
      <Real unit="N" start="0"/>
    </ScalarVariable>
    <ScalarVariable name="Mx" valueReference="3" description="shutter mount load Mx (connect the shutter FMU's output Mx)" causality="input" variability="continuous">
      <Real unit="N.m" start="0"/>
    </ScalarVariable>
    <ScalarVariable name="My" valueReference="4" description="shutter mount load My (connect the shutter FMU's output My)" causality="input" variability="continuous">
      <Real unit="N.m" start="0"/>
    </ScalarVariable>
    <ScalarVariable name="Mz" valueReference="5" description="shutter mount load Mz (connect the shutter FMU's output Mz)" causality="input" variability="continuous">
      <Real unit="N.m" start="0"/>
    </ScalarVariable>
    <ScalarVariable name="los.x" valueReference="6" description="line-of-sight error about x" causality="output" variability="continuous">
      <Real unit="arcsec"/>
    </ScalarVariable>
    <ScalarVariable name="los.y" valueReference="7" description="line-of-sight error about y" causality="output" variability="continuous">
      <Real unit="arcsec"/>
    </ScalarVariable>
    <ScalarVariable name="jitter.rms_x" valueReference="8" description="RMS of los.x about its mean over the exposure so far" causality="output" variability="continuous">
      <Real unit="arcsec"/>
    </ScalarVariable>
    <ScalarVariable name="jitter.rms_y" valueReference="9" description="RMS of los.y about its mean over the exposure so far" causality="output" variability="continuous">
      <Real unit="arcsec"/>
    </ScalarVariable>
    <ScalarVariable name="psf.ree80" valueReference="10" description="80 % encircled-energy radius of the optical PSF blurred by the jitter (elliptical Gaussian, exact)" causality="output" variability="continuous">
      <Real unit="arcsec"/>
    </ScalarVariable>
    <ScalarVariable name="psf.ellipticity" valueReference="11" description="(a² − b²)/(a² + b²) of the combined PSF second moments" causality="output" variability="continuous">
      <Real unit="1"/>
    </ScalarVariable>
    <ScalarVariable name="psf.ree80_ok" valueReference="12" description="psf.ree80 ≤ budget.ree80" causality="output" variability="discrete">
      <Boolean/>
    </ScalarVariable>
    <ScalarVariable name="psf.ellipticity_ok" valueReference="13" description="psf.ellipticity ≤ budget.ellipticity" causality="output" variability="discrete">
      <Boolean/>
    </ScalarVariable>
    <ScalarVariable name="mode[1].frequency" valueReference="14" description="mode 1: natural frequency" causality="parameter" variability="fixed" initial="exact">
      <Real unit="Hz" min="0.000001" max="100000" start="2"/>
    </ScalarVariable>
    <ScalarVariable name="mode[1].damping_ratio" valueReference="15" description="mode 1: modal damping ratio (underdamped)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="1" min="0" max="1" start="0.7"/>
    </ScalarVariable>
    <ScalarVariable name="mode[1].input_gain_Fx" valueReference="16" description="mode 1: modal force per unit load (b)" causality="parameter" variability="fixed" initial="exact">
      <Real start="0"/>
    </ScalarVariable>
    <ScalarVariable name="mode[1].input_gain_Fy" valueReference="17" description="mode 1: modal force per unit load (b)" causality="parameter" variability="fixed" initial="exact">
      <Real start="0.00001"/>
    </ScalarVariable>
    <ScalarVariable name="mode[1].input_gain_Fz" valueReference="18" description="mode 1: modal force per unit load (b)" causality="parameter" variability="fixed" initial="exact">
      <Real start="-0.00001"/>
    </ScalarVariable>
    <ScalarVariable name="mode[1].input_gain_Mx" valueReference="19" description="mode 1: modal force per unit load (b)" causality="parameter" variability="fixed" initial="exact">
      <Real start="0"/>
    </ScalarVariable>
    <ScalarVariable name="mode[1].input_gain_My" valueReference="20" description="mode 1: modal force per unit load (b)" causality="parameter" variability="fixed" initial="exact">
      <Real start="0.00001"/>
    </ScalarVariable>
    <ScalarVariable name="mode[1].input_gain_Mz" valueReference="21" description="mode 1: modal force per unit load (b)" causality="parameter" variability="fixed" initial="exact">
      <Real start="0.00001"/>
    </ScalarVariable>
    <ScalarVariable name="mode[1].los_gain_x" valueReference="22" description="mode 1: LOS x per unit modal coordinate (C) [arcsec]" causality="parameter" variability="fixed" initial="exact">
      <Real start="165011.8449976771"/>
    </ScalarVariable>
    <ScalarVariable name="mode[1].los_gain_y" valueReference="23" description="mode 1: LOS y per unit modal coordinate (C) [arcsec]" causality="parameter" variability="fixed" initial="exact">
      <Real start="123758.88374825781"/>
    </ScalarVariable>
    <ScalarVariable name="mode[2].frequency" valueReference="24" description="mode 2: natural frequency" causality="parameter" variability="fixed" initial="exact">
      <Real unit="Hz" min="0.000001" max="100000" start="45"/>
    </ScalarVariable>
    <ScalarVariable name="mode[2].damping_ratio" valueReference="25" description="mode 2: modal damping ratio (underdamped)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="1" min="0" max="1" start="0.01"/>
    </ScalarVariable>
    <ScalarVariable name="mode[2].input_gain_Fx" valueReference="26" description="mode 2: modal force per unit load (b)" causality="parameter" variability="fixed" initial="exact">
      <Real start="0"/>
    </ScalarVariable>
    <ScalarVariable name="mode[2].input_gain_Fy" valueReference="27" description="mode 2: modal force per unit load (b)" causality="parameter" variability="fixed" initial="exact">
      <Real start="3.197751825952952"/>
    </ScalarVariable>
    <ScalarVariable name="mode[2].input_gain_Fz" valueReference="28" description="mode 2: modal force per unit load (b)" causality="parameter" variability="fixed" initial="exact">
      <Real start="4.796627738929428"/>
    </ScalarVariable>
    <ScalarVariable name="mode[2].input_gain_Mx" valueReference="29" description="mode 2: modal force per unit load (b)" causality="parameter" variability="fixed" initial="exact">
      <Real start="0"/>
    </ScalarVariable>
    <ScalarVariable name="mode[2].input_gain_My" valueReference="30" description="mode 2: modal force per unit load (b)" causality="parameter" variability="fixed" initial="exact">
      <Real start="0"/>
    </ScalarVariable>
    <ScalarVariable name="mode[2].input_gain_Mz" valueReference="31" description="mode 2: modal force per unit load (b)" causality="parameter" variability="fixed" initial="exact">
      <Real start="0"/>
    </ScalarVariable>
    <ScalarVariable name="mode[2].los_gain_x" valueReference="32" description="mode 2: LOS x per unit modal coordinate (C) [arcsec]" causality="parameter" variability="fixed" initial="exact">
      <Real start="0.6"/>
    </ScalarVariable>
    <ScalarVariable name="mode[2].los_gain_y" valueReference="33" description="mode 2: LOS y per unit modal coordinate (C) [arcsec]" causality="parameter" variability="fixed" initial="exact">
      <Real start="0.8"/>
    </ScalarVariable>
    <ScalarVariable name="mode[3].frequency" valueReference="34" description="mode 3: natural frequency" causality="parameter" variability="fixed" initial="exact">
      <Real unit="Hz" min="0.000001" max="100000" start="120"/>
    </ScalarVariable>
    <ScalarVariable name="mode[3].damping_ratio" valueReference="35" description="mode 3: modal damping ratio (underdamped)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="1" min="0" max="1" start="0.02"/>
    </ScalarVariable>
    <ScalarVariable name="mode[3].input_gain_Fx" valueReference="36" description="mode 3: modal force per unit load (b)" causality="parameter" variability="fixed" initial="exact">
      <Real start="0"/>
    </ScalarVariable>
    <ScalarVariable name="mode[3].input_gain_Fy" valueReference="37" description="mode 3: modal force per unit load (b)" causality="parameter" variability="fixed" initial="exact">
      <Real start="0"/>
    </ScalarVariable>
    <ScalarVariable name="mode[3].input_gain_Fz" valueReference="38" description="mode 3: modal force per unit load (b)" causality="parameter" variability="fixed" initial="exact">
      <Real start="0"/>
    </ScalarVariable>
    <ScalarVariable name="mode[3].input_gain_Mx" valueReference="39" description="mode 3: modal force per unit load (b)" causality="parameter" variability="fixed" initial="exact">
      <Real start="0"/>
    </ScalarVariable>
    <ScalarVariable name="mode[3].input_gain_My" valueReference="40" description="mode 3: modal force per unit load (b)" causality="parameter" variability="fixed" initial="exact">
      <Real start="142.12230337568673"/>
    </ScalarVariable>
    <ScalarVariable name="mode[3].input_gain_Mz" valueReference="41" description="mode 3: modal force per unit load (b)" causality="parameter" variability="fixed" initial="exact">
      <Real start="113.69784270054939"/>
    </ScalarVariable>
    <ScalarVariable name="mode[3].los_gain_x" valueReference="42" description="mode 3: LOS x per unit modal coordinate (C) [arcsec]" causality="parameter" variability="fixed" initial="exact">
      <Real start="0.8"/>
    </ScalarVariable>
    <ScalarVariable name="mode[3].los_gain_y" valueReference="43" description="mode 3: LOS y per unit modal coordinate (C) [arcsec]" causality="parameter" variability="fixed" initial="exact">
      <Real start="-0.6"/>
    </ScalarVariable>
    <ScalarVariable name="mode[4].frequency" valueReference="44" description="mode 4: natural frequency" causality="parameter" variability="fixed" initial="exact">
      <Real unit="Hz" min="0.000001" max="100000" start="300"/>
    </ScalarVariable>
    <ScalarVariable name="mode[4].damping_ratio" valueReference="45" description="mode 4: modal damping ratio (underdamped)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="1" min="0" max="1" start="0.02"/>
    </ScalarVariable>
    <ScalarVariable name="mode[4].input_gain_Fx" valueReference="46" description="mode 4: modal force per unit load (b)" causality="parameter" variability="fixed" initial="exact">
      <Real start="71.06115168784338"/>
    </ScalarVariable>
    <ScalarVariable name="mode[4].input_gain_Fy" valueReference="47" description="mode 4: modal force per unit load (b)" causality="parameter" variability="fixed" initial="exact">
      <Real start="71.06115168784338"/>
    </ScalarVariable>
    <ScalarVariable name="mode[4].input_gain_Fz" valueReference="48" description="mode 4: modal force per unit load (b)" causality="parameter" variability="fixed" initial="exact">
      <Real start="71.06115168784338"/>
    </ScalarVariable>
    <ScalarVariable name="mode[4].input_gain_Mx" valueReference="49" description="mode 4: modal force per unit load (b)" causality="parameter" variability="fixed" initial="exact">
      <Real start="0"/>
    </ScalarVariable>
    <ScalarVariable name="mode[4].input_gain_My" valueReference="50" description="mode 4: modal force per unit load (b)" causality="parameter" variability="fixed" initial="exact">
      <Real start="0"/>
    </ScalarVariable>
    <ScalarVariable name="mode[4].input_gain_Mz" valueReference="51" description="mode 4: modal force per unit load (b)" causality="parameter" variability="fixed" initial="exact">
      <Real start="0"/>
    </ScalarVariable>
    <ScalarVariable name="mode[4].los_gain_x" valueReference="52" description="mode 4: LOS x per unit modal coordinate (C) [arcsec]" causality="parameter" variability="fixed" initial="exact">
      <Real start="0.7071067811865475"/>
    </ScalarVariable>
    <ScalarVariable name="mode[4].los_gain_y" valueReference="53" description="mode 4: LOS y per unit modal coordinate (C) [arcsec]" causality="parameter" variability="fixed" initial="exact">
      <Real start="0.7071067811865475"/>
    </ScalarVariable>
    <ScalarVariable name="structure.damping_scale" valueReference="54" description="every mode's damping ratio is multiplied by this" causality="parameter" variability="fixed" initial="exact">
      <Real unit="1" min="0" start="1"/>
    </ScalarVariable>
    <ScalarVariable name="exposure.start" valueReference="55" description="start of the exposure window" causality="parameter" variability="fixed" initial="exact">
      <Real unit="s" min="0" start="0"/>
    </ScalarVariable>
    <ScalarVariable name="exposure.duration" valueReference="56" description="length of the exposure window" causality="parameter" variability="fixed" initial="exact">
      <Real unit="s" min="0" start="2.42"/>
    </ScalarVariable>
    <ScalarVariable name="optics.ree80" valueReference="57" description="R_EE80 of the optical PSF alone (circular Gaussian)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="arcsec" min="0" start="0.15"/>
    </ScalarVariable>
    <ScalarVariable name="budget.ree80" valueReference="58" description="R_EE80 budget (the survey camera's 0.17 arcsec)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="arcsec" min="0" start="0.17"/>
    </ScalarVariable>
    <ScalarVariable name="budget.ellipticity" valueReference="59" description="PSF ellipticity budget (0.15)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="1" min="0" start="0.15"/>
    </ScalarVariable>
    <ScalarVariable name="mode[1].eta" valueReference="60" description="mode 1: modal coordinate η (a continuous state)" causality="local" variability="continuous" initial="calculated">
      <Real/>
    </ScalarVariable>
    <ScalarVariable name="mode[2].eta" valueReference="61" description="mode 2: modal coordinate η (a continuous state)" causality="local" variability="continuous" initial="calculated">
      <Real/>
    </ScalarVariable>
    <ScalarVariable name="mode[3].eta" valueReference="62" description="mode 3: modal coordinate η (a continuous state)" causality="local" variability="continuous" initial="calculated">
      <Real/>
    </ScalarVariable>
    <ScalarVariable name="mode[4].eta" valueReference="63" description="mode 4: modal coordinate η (a continuous state)" causality="local" variability="continuous" initial="calculated">
      <Real/>
    </ScalarVariable>
    <ScalarVariable name="mode[1].eta_rate" valueReference="64" description="mode 1: modal rate η̇ (a continuous state)" causality="local" variability="continuous" initial="calculated">
      <Real derivative="61"/>
    </ScalarVariable>
    <ScalarVariable name="mode[2].eta_rate" valueReference="65" description="mode 2: modal rate η̇ (a continuous state)" causality="local" variability="continuous" initial="calculated">
      <Real derivative="62"/>
    </ScalarVariable>
    <ScalarVariable name="mode[3].eta_rate" valueReference="66" description="mode 3: modal rate η̇ (a continuous state)" causality="local" variability="continuous" initial="calculated">
      <Real derivative="63"/>
    </ScalarVariable>
    <ScalarVariable name="mode[4].eta_rate" valueReference="67" description="mode 4: modal rate η̇ (a continuous state)" causality="local" variability="continuous" initial="calculated">
      <Real derivative="64"/>
    </ScalarVariable>
    <ScalarVariable name="exposure.los_integral_x" valueReference="68" description="time integral of los.x over the exposure window so far (a continuous state; Model Exchange)" causality="local" variability="continuous" initial="calculated">
      <Real unit="arcsec.s"/>
    </ScalarVariable>
    <ScalarVariable name="exposure.los_integral_y" valueReference="69" description="time integral of los.y over the exposure window so far (a continuous state; Model Exchange)" causality="local" variability="continuous" initial="calculated">
      <Real unit="arcsec.s"/>
    </ScalarVariable>
    <ScalarVariable name="exposure.los_square_integral_xx" valueReference="70" description="time integral of los.x² over the exposure window so far (a continuous state; Model Exchange)" causality="local" variability="continuous" initial="calculated">
      <Real unit="arcsec2.s"/>
    </ScalarVariable>
    <ScalarVariable name="exposure.los_square_integral_xy" valueReference="71" description="time integral of los.x·los.y over the exposure window so far (a continuous state; Model Exchange)" causality="local" variability="continuous" initial="calculated">
      <Real unit="arcsec2.s"/>
    </ScalarVariable>
    <ScalarVariable name="exposure.los_square_integral_yy" valueReference="72" description="time integral of los.y² over the exposure window so far (a continuous state; Model Exchange)" causality="local" variability="continuous" initial="calculated">
      <Real unit="arcsec2.s"/>
    </ScalarVariable>
    <ScalarVariable name="der(mode[1].eta_rate)" valueReference="73" description="mode 1: modal acceleration η̈" causality="local" variability="continuous" initial="calculated">
      <Real derivative="65"/>
    </ScalarVariable>
    <ScalarVariable name="der(mode[2].eta_rate)" valueReference="74" description="mode 2: modal acceleration η̈" causality="local" variability="continuous" initial="calculated">
      <Real derivative="66"/>
    </ScalarVariable>
    <ScalarVariable name="der(mode[3].eta_rate)" valueReference="75" description="mode 3: modal acceleration η̈" causality="local" variability="continuous" initial="calculated">
      <Real derivative="67"/>
    </ScalarVariable>
    <ScalarVariable name="der(mode[4].eta_rate)" valueReference="76" description="mode 4: modal acceleration η̈" causality="local" variability="continuous" initial="calculated">
      <Real derivative="68"/>
    </ScalarVariable>
    <ScalarVariable name="der(exposure.los_integral_x)" valueReference="77" description="los.x inside the exposure window, 0 outside" causality="local" variability="continuous" initial="calculated">
      <Real unit="arcsec" derivative="69"/>
    </ScalarVariable>
    <ScalarVariable name="der(exposure.los_integral_y)" valueReference="78" description="los.y inside the exposure window, 0 outside" causality="local" variability="continuous" initial="calculated">
      <Real unit="arcsec" derivative="70"/>
    </ScalarVariable>
    <ScalarVariable name="der(exposure.los_square_integral_xx)" valueReference="79" description="los.x² inside the exposure window, 0 outside" causality="local" variability="continuous" initial="calculated">
      <Real unit="arcsec2" derivative="71"/>
    </ScalarVariable>
    <ScalarVariable name="der(exposure.los_square_integral_xy)" valueReference="80" description="los.x·los.y inside the exposure window, 0 outside" causality="local" variability="continuous" initial="calculated">
      <Real unit="arcsec2" derivative="72"/>
    </ScalarVariable>
    <ScalarVariable name="der(exposure.los_square_integral_yy)" valueReference="81" description="los.y² inside the exposure window, 0 outside" causality="local" variability="continuous" initial="calculated">
      <Real unit="arcsec2" derivative="73"/>
    </ScalarVariable>
  </ModelVariables>
  <ModelStructure>
    <Outputs>
      <Unknown index="7" dependencies="61 62 63 64 65 66 67 68 69 70 71 72 73"/>
      <Unknown index="8" dependencies="61 62 63 64 65 66 67 68 69 70 71 72 73"/>
      <Unknown index="9" dependencies="61 62 63 64 65 66 67 68 69 70 71 72 73"/>
      <Unknown index="10" dependencies="61 62 63 64 65 66 67 68 69 70 71 72 73"/>
      <Unknown index="11" dependencies="61 62 63 64 65 66 67 68 69 70 71 72 73"/>
      <Unknown index="12" dependencies="61 62 63 64 65 66 67 68 69 70 71 72 73"/>
      <Unknown index="13" dependencies="61 62 63 64 65 66 67 68 69 70 71 72 73"/>
      <Unknown index="14" dependencies="61 62 63 64 65 66 67 68 69 70 71 72 73"/>
    </Outputs>
    <Derivatives>
      <Unknown index="65"/>
      <Unknown index="66"/>
      <Unknown index="67"/>
      <Unknown index="68"/>
      <Unknown index="74"/>
      <Unknown index="75"/>
      <Unknown index="76"/>
      <Unknown index="77"/>
      <Unknown index="78"/>
      <Unknown index="79"/>
      <Unknown index="80"/>
      <Unknown index="81"/>
      <Unknown index="82"/>
    </Derivatives>
    <InitialUnknowns>
      <Unknown index="7"/>
      <Unknown index="8"/>
      <Unknown index="9"/>
      <Unknown index="10"/>
      <Unknown index="11"/>
      <Unknown index="12"/>
      <Unknown index="13"/>
      <Unknown index="14"/>
      <Unknown index="61"/>
      <Unknown index="62"/>
      <Unknown index="63"/>
      <Unknown index="64"/>
      <Unknown index="65"/>
      <Unknown index="66"/>
      <Unknown index="67"/>
      <Unknown index="68"/>
      <Unknown index="69"/>
      <Unknown index="70"/>
      <Unknown index="71"/>
      <Unknown index="72"/>
      <Unknown index="73"/>
      <Unknown index="74"/>
      <Unknown index="75"/>
      <Unknown index="76"/>
      <Unknown index="77"/>
      <Unknown index="78"/>
      <Unknown index="79"/>
      <Unknown index="80"/>
      <Unknown index="81"/>
      <Unknown index="82"/>
    </InitialUnknowns>
  </ModelStructure>
</fmiModelDescription>
