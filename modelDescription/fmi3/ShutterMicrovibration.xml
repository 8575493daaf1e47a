<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="3.0" modelName="ShutterMicrovibration" instantiationToken="{bed7a6b2-7b0f-54da-a2f7-9a85bfbc9f50}" description="Micro-vibration of the CSST survey-camera shutter: a rigid 5-DOF shaft on a preloaded pair of angular-contact ball bearings with Hertzian contacts, blade and cage imbalance; outputs the loads a force plate under the housing reads" author="shutter-fmu developers" version="0.1.0" license="MIT OR Apache-2.0" generationTool="shutter-fmu 0.1.0" variableNamingConvention="structured">
  <ModelExchange modelIdentifier="ShutterMicrovibration" needsExecutionTool="false" canBeInstantiatedOnlyOncePerProcess="false" canGetAndSetFMUState="true" canSerializeFMUState="true" providesDirectionalDerivatives="true" providesAdjointDerivatives="false" providesPerElementDependencies="false" needsCompletedIntegratorStep="false" providesEvaluateDiscreteStates="false"/>
  <CoSimulation modelIdentifier="ShutterMicrovibration" needsExecutionTool="false" canBeInstantiatedOnlyOncePerProcess="false" canGetAndSetFMUState="true" canSerializeFMUState="true" providesDirectionalDerivatives="false" providesAdjointDerivatives="false" providesPerElementDependencies="false" canHandleVariableCommunicationStepSize="true" maxOutputDerivativeOrder="0" providesIntermediateUpdate="false" mightReturnEarlyFromDoStep="false" hasEventMode="false" providesEvaluateDiscreteStates="false"/>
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
    <Unit name="N.m.s/rad">
      <BaseUnit kg="1" m="2" s="-1" rad="-1"/>
    </Unit>
    <Unit name="N.m/rad">
      <BaseUnit kg="1" m="2" s="-2" rad="-1"/>
    </Unit>
    <Unit name="N.s/m">
      <BaseUnit kg="1" s="-1"/>
    </Unit>
    <Unit name="N/m">
      <BaseUnit kg="1" s="-2"/>
    </Unit>
    <Unit name="N/m1.5"/>
    <Unit name="Pa">
      <BaseUnit kg="1" m="-1" s="-2"/>
    </Unit>
    <Unit name="kg">
      <BaseUnit kg="1"/>
    </Unit>
    <Unit name="kg.m">
      <BaseUnit kg="1" m="1"/>
    </Unit>
    <Unit name="kg.m2">
      <BaseUnit kg="1" m="2"/>
    </Unit>
    <Unit name="m">
      <BaseUnit m="1"/>
    </Unit>
    <Unit name="m/s">
      <BaseUnit m="1" s="-1"/>
    </Unit>
    <Unit name="m/s2">
      <BaseUnit m="1" s="-2"/>
    </Unit>
    <Unit name="rad">
      <BaseUnit rad="1"/>
      <DisplayUnit name="deg" factor="57.29577951308232"/>
    </Unit>
    <Unit name="rad/s">
      <BaseUnit s="-1" rad="1"/>
      <DisplayUnit name="rpm" factor="9.549296585513721"/>
    </Unit>
    <Unit name="rad/s2">
      <BaseUnit s="-2" rad="1"/>
    </Unit>
    <Unit name="s">
      <BaseUnit s="1"/>
    </Unit>
  </UnitDefinitions>
  <TypeDefinitions>
    <EnumerationType name="bearing.arrangement.choices">
      <Item name="DB" value="0"/>
      <Item name="DF" value="1"/>
    </EnumerationType>
    <EnumerationType name="bearing.cage_formula.choices">
      <Item name="standard" value="0"/>
      <Item name="paper" value="1"/>
    </EnumerationType>
    <EnumerationType name="solver.method.choices">
      <Item name="adaptive" value="0"/>
      <Item name="rk4" value="1"/>
      <Item name="rosenbrock" value="2"/>
      <Item name="automatic" value="3"/>
    </EnumerationType>
    <EnumerationType name="drive.source.choices">
      <Item name="input" value="0"/>
      <Item name="trapezoid" value="1"/>
    </EnumerationType>
  </TypeDefinitions>
  <LogCategories>
    <Category name="logStatusWarning" description="warnings"/>
    <Category name="logStatusDiscard" description="steps that could not be computed"/>
    <Category name="logStatusError" description="errors: illegal calls, bad arguments and values"/>
    <Category name="logStatusFatal" description="internal faults"/>
    <Category name="logCalls" description="a line for every FMI call (debug)"/>
  </LogCategories>
  <DefaultExperiment startTime="0" stopTime="2.42" stepSize="0.001"/>
  <ModelVariables>
    <Float64 name="time" valueReference="99" description="simulation time" causality="independent" variability="continuous" unit="s"/>
    <Float64 name="omega" valueReference="0" description="nominal shaft speed ω_nom (used when drive.source = 0): from the instant it is set, linear with the slope omega_dot (or the one fmi2SetRealInputDerivatives sets), until set again" causality="input" variability="continuous" unit="rad/s" min="-50" max="50" start="0"/>
    <Float64 name="Fx" valueReference="1" description="axial force on the plate (along the shaft)" causality="output" variability="continuous" unit="N"/>
    <Float64 name="Fy" valueReference="2" description="radial force on the plate along y" causality="output" variability="continuous" unit="N"/>
    <Float64 name="Fz" valueReference="3" description="radial force on the plate along z" causality="output" variability="continuous" unit="N"/>
    <Float64 name="Mx" valueReference="4" description="moment on the plate about x (drive reaction −I_p ω̇)" causality="output" variability="continuous" unit="N.m"/>
    <Float64 name="My" valueReference="5" description="moment on the plate about y, at the plate reference point" causality="output" variability="continuous" unit="N.m"/>
    <Float64 name="Mz" valueReference="6" description="moment on the plate about z, at the plate reference point" causality="output" variability="continuous" unit="N.m"/>
    <Float64 name="shaft.x" valueReference="7" description="axial displacement of the shaft at O" causality="output" variability="continuous" unit="m"/>
    <Float64 name="shaft.y" valueReference="8" description="radial displacement of the shaft at O along y" causality="output" variability="continuous" unit="m"/>
    <Float64 name="shaft.z" valueReference="9" description="radial displacement of the shaft at O along z" causality="output" variability="continuous" unit="m"/>
    <Float64 name="shaft.theta_y" valueReference="10" description="tilt of the shaft about y" causality="output" variability="continuous" unit="rad"/>
    <Float64 name="shaft.theta_z" valueReference="11" description="tilt of the shaft about z" causality="output" variability="continuous" unit="rad"/>
    <Float64 name="shaft.angle" valueReference="12" description="shaft spin angle α" causality="output" variability="continuous" unit="rad"/>
    <Float64 name="shaft.speed" valueReference="13" description="shaft spin speed ω (with ripple)" causality="output" variability="continuous" unit="rad/s" derivative="12"/>
    <Float64 name="bearing.min_deflection" valueReference="14" description="smallest ball contact deflection δ; ≤ 0 means a ball lost contact" causality="output" variability="continuous" unit="m"/>
    <Float64 name="bearing.max_ball_load" valueReference="15" description="largest ball contact load" causality="output" variability="continuous" unit="N"/>
    <Float64 name="drive.speed" valueReference="16" description="set speed ω_set of the built-in trapezoid stroke (and of `--profile constant`)" causality="parameter" variability="fixed" initial="exact" unit="rad/s" min="-50" max="50" start="0.75"/>
    <Float64 name="drive.start_time" valueReference="17" description="time t₀ at which the trapezoid stroke starts" causality="parameter" variability="fixed" initial="exact" unit="s" min="0" max="1000000" start="0.1"/>
    <Float64 name="drive.accel_time" valueReference="18" description="ramp-up time t_acc of the trapezoid" causality="parameter" variability="fixed" initial="exact" unit="s" min="0" max="1000" start="0.01"/>
    <Float64 name="drive.hold_time" valueReference="19" description="constant-speed time t_hold of the trapezoid" causality="parameter" variability="fixed" initial="exact" unit="s" min="0" max="1000000" start="2"/>
    <Float64 name="drive.decel_time" valueReference="20" description="ramp-down time t_dec of the trapezoid" causality="parameter" variability="fixed" initial="exact" unit="s" min="0" max="1000" start="0.01"/>
    <Float64 name="drive.ripple_amplitude" valueReference="21" description="relative speed ripple ε of the drive" causality="parameter" variability="fixed" initial="exact" unit="1" min="0" max="1" start="0"/>
    <Float64 name="drive.ripple_order" valueReference="22" description="ripple order n_r (cycles per shaft revolution)" causality="parameter" variability="fixed" initial="exact" unit="1" min="0" max="1000" start="1"/>
    <Float64 name="drive.ripple_phase" valueReference="23" description="ripple phase ψ_r" causality="parameter" variability="fixed" initial="exact" unit="rad" min="-1000" max="1000" start="0"/>
    <Float64 name="shaft.mass" valueReference="24" description="mass m_s of the shaft part (shaft, hub, motor rotor: all that turns but the blade)" causality="parameter" variability="fixed" initial="exact" unit="kg" min="0" max="10000" start="0.5"/>
    <Float64 name="shaft.center_x" valueReference="25" description="axial position x_s of the shaft part's centre of mass from O" causality="parameter" variability="fixed" initial="exact" unit="m" min="-10" max="10" start="0"/>
    <Float64 name="shaft.inertia_transverse" valueReference="26" description="transverse inertia I_st of the shaft part about its own centre" causality="parameter" variability="fixed" initial="exact" unit="kg.m2" min="0" max="10000" start="0.0076"/>
    <Float64 name="shaft.inertia_polar" valueReference="27" description="polar inertia I_sp of the shaft part about the shaft axis" causality="parameter" variability="fixed" initial="exact" unit="kg.m2" min="0" max="10000" start="0.004611"/>
    <Float64 name="blade.mass" valueReference="28" description="blade mass m_p (its centre at axial offset d, radius r)" causality="parameter" variability="fixed" initial="exact" unit="kg" min="0" max="10000" start="1"/>
    <Float64 name="blade.radius" valueReference="29" description="radial eccentricity r of the blade's mass centre" causality="parameter" variability="fixed" initial="exact" unit="m" min="0" max="10" start="0.117"/>
    <Float64 name="blade.axial_offset" valueReference="30" description="axial offset d of the blade's mass centre from O" causality="parameter" variability="fixed" initial="exact" unit="m" min="-10" max="10" start="0.17"/>
    <Float64 name="blade.inertia_axial" valueReference="31" description="blade's own inertia J_bx about the axis direction through its centre" causality="parameter" variability="fixed" initial="exact" unit="kg.m2" min="0" max="10000" start="0"/>
    <Float64 name="blade.inertia_radial" valueReference="32" description="blade's own inertia J_be about its radial direction e(α) through its centre" causality="parameter" variability="fixed" initial="exact" unit="kg.m2" min="0" max="10000" start="0"/>
    <Float64 name="blade.inertia_normal" valueReference="33" description="blade's own inertia J_bt about its normal t(α) through its centre" causality="parameter" variability="fixed" initial="exact" unit="kg.m2" min="0" max="10000" start="0.004511"/>
    <Int32 name="bearing.balls" valueReference="34" description="number of balls Z per bearing" causality="parameter" variability="fixed" initial="exact" min="3" max="200" start="10"/>
    <Float64 name="bearing.ball_diameter" valueReference="35" description="ball diameter D_b" causality="parameter" variability="fixed" initial="exact" unit="m" min="0" max="1" start="0.0047625"/>
    <Float64 name="bearing.pitch_diameter" valueReference="36" description="pitch diameter D_m" causality="parameter" variability="fixed" initial="exact" unit="m" min="0" max="10" start="0.018"/>
    <Float64 name="bearing.contact_angle" valueReference="37" description="nominal contact angle α_c" causality="parameter" variability="fixed" initial="exact" unit="rad" displayUnit="deg" min="0" max="1.5707963267948966" start="0.2617993877991494"/>
    <Float64 name="bearing.inner_conformity" valueReference="38" description="inner groove conformity f_i = groove radius / D_b" causality="parameter" variability="fixed" initial="exact" unit="1" min="0.5" max="1" start="0.52"/>
    <Float64 name="bearing.outer_conformity" valueReference="39" description="outer groove conformity f_o = groove radius / D_b" causality="parameter" variability="fixed" initial="exact" unit="1" min="0.5" max="1" start="0.53"/>
    <Float64 name="bearing.youngs_modulus" valueReference="40" description="Young's modulus E of balls and races" causality="parameter" variability="fixed" initial="exact" unit="Pa" min="0" max="10000000000000" start="208000000000"/>
    <Float64 name="bearing.poisson_ratio" valueReference="41" description="Poisson's ratio ν of balls and races" causality="parameter" variability="fixed" initial="exact" unit="1" min="0" max="0.5" start="0.3"/>
    <Float64 name="bearing.hertz_constant" valueReference="42" description="ball Hertz constant K_b; 0 derives it from the geometry (Brewe–Hamrock)" causality="parameter" variability="fixed" initial="exact" unit="N/m1.5" min="0" max="1000000000000000" start="0"/>
    <Float64 name="bearing.preload" valueReference="43" description="axial preload F_pre carried by each bearing of the pair" causality="parameter" variability="fixed" initial="exact" unit="N" min="0" max="1000000" start="50"/>
    <Float64 name="bearing.span" valueReference="44" description="distance L between the two bearing stations" causality="parameter" variability="fixed" initial="exact" unit="m" min="0" max="10" start="0.02"/>
    <Enumeration name="bearing.arrangement" valueReference="45" description="duplex arrangement: DB back-to-back, DF face-to-face (0 = DB, 1 = DF)" causality="parameter" variability="fixed" initial="exact" declaredType="bearing.arrangement.choices" start="0"/>
    <Float64 name="bearing.contact_damping" valueReference="46" description="contact damping c_b per ball along its contact normal" causality="parameter" variability="fixed" initial="exact" unit="N.s/m" min="0" max="1000000000" start="1380"/>
    <Float64 name="bearing.cage_imbalance" valueReference="47" description="cage imbalance U_b per bearing" causality="parameter" variability="fixed" initial="exact" unit="kg.m" min="0" max="1" start="0.0000001"/>
    <Enumeration name="bearing.cage_formula" valueReference="48" description="cage speed ratio: standard ½(1 − γ) (inner ring turning) or the paper's ½(1 + γ) (0 = standard, 1 = paper)" causality="parameter" variability="fixed" initial="exact" declaredType="bearing.cage_formula.choices" start="0"/>
    <Float64 name="mount.axial_stiffness" valueReference="49" description="optional linear axial mount stiffness, parallel to the bearings" causality="parameter" variability="fixed" initial="exact" unit="N/m" min="0" max="10000000000000" start="0"/>
    <Float64 name="mount.radial_stiffness" valueReference="50" description="optional linear radial mount stiffness (each of y, z)" causality="parameter" variability="fixed" initial="exact" unit="N/m" min="0" max="10000000000000" start="0"/>
    <Float64 name="mount.tilt_stiffness" valueReference="51" description="optional linear tilt mount stiffness (each of θy, θz)" causality="parameter" variability="fixed" initial="exact" unit="N.m/rad" min="0" max="10000000000000" start="0"/>
    <Float64 name="mount.axial_damping" valueReference="52" description="optional linear axial mount damping" causality="parameter" variability="fixed" initial="exact" unit="N.s/m" min="0" max="1000000000" start="0"/>
    <Float64 name="mount.radial_damping" valueReference="53" description="optional linear radial mount damping" causality="parameter" variability="fixed" initial="exact" unit="N.s/m" min="0" max="1000000000" start="0"/>
    <Float64 name="mount.tilt_damping" valueReference="54" description="optional linear tilt mount damping" causality="parameter" variability="fixed" initial="exact" unit="N.m.s/rad" min="0" max="1000000000" start="0"/>
    <Float64 name="plate.offset_x" valueReference="55" description="x of the force plate's reference point P relative to O" causality="parameter" variability="fixed" initial="exact" unit="m" min="-100" max="100" start="0"/>
    <Float64 name="plate.offset_y" valueReference="56" description="y of the force plate's reference point P relative to O" causality="parameter" variability="fixed" initial="exact" unit="m" min="-100" max="100" start="0"/>
    <Float64 name="plate.offset_z" valueReference="57" description="z of the force plate's reference point P relative to O" causality="parameter" variability="fixed" initial="exact" unit="m" min="-100" max="100" start="0"/>
    <Float64 name="environment.gravity_x" valueReference="58" description="gravity along x (0 in orbit; ground tests)" causality="parameter" variability="fixed" initial="exact" unit="m/s2" min="-100" max="100" start="0"/>
    <Float64 name="environment.gravity_y" valueReference="59" description="gravity along y" causality="parameter" variability="fixed" initial="exact" unit="m/s2" min="-100" max="100" start="0"/>
    <Float64 name="environment.gravity_z" valueReference="60" description="gravity along z" causality="parameter" variability="fixed" initial="exact" unit="m/s2" min="-100" max="100" start="0"/>
    <Float64 name="initial.angle" valueReference="61" description="initial shaft angle α₀ (blade along e(α₀))" causality="parameter" variability="fixed" initial="exact" unit="rad" displayUnit="deg" min="-1000" max="1000" start="0"/>
    <Enumeration name="solver.method" valueReference="62" description="time integration: adaptive Dormand–Prince 5(4), fixed-step classical RK4, the stiff Rosenbrock method RODAS4, or automatic (Dormand–Prince while the bearing modes ring, RODAS4 where it takes longer steps) (0 = adaptive, 1 = rk4, 2 = rosenbrock, 3 = automatic)" causality="parameter" variability="fixed" initial="exact" declaredType="solver.method.choices" start="3"/>
    <Float64 name="solver.tolerance" valueReference="63" description="relative error tolerance of the adaptive solvers (on states scaled by the preload deflection)" causality="parameter" variability="fixed" initial="exact" unit="1" min="0.0000000000001" max="0.01" start="0.000000001"/>
    <Float64 name="solver.max_step" valueReference="64" description="largest step of the adaptive solvers; the fixed step of RK4" causality="parameter" variability="fixed" initial="exact" unit="s" min="0.00000001" max="1" start="0.1"/>
    <Enumeration name="drive.source" valueReference="65" description="source of ω_nom: 0 = the input omega, 1 = the built-in trapezoid stroke (drive.* parameters)" causality="parameter" variability="fixed" initial="exact" declaredType="drive.source.choices" start="1"/>
    <Float64 name="derived.hertz_constant" valueReference="66" description="ball Hertz constant K_b in use" causality="calculatedParameter" variability="fixed" initial="calculated" unit="N/m1.5"/>
    <Float64 name="derived.preload_ball_load" valueReference="67" description="ball load Q₀ at the preload" causality="calculatedParameter" variability="fixed" initial="calculated" unit="N"/>
    <Float64 name="derived.preload_deflection" valueReference="68" description="ball deflection δ₀ at the preload" causality="calculatedParameter" variability="fixed" initial="calculated" unit="m"/>
    <Float64 name="derived.ball_stiffness" valueReference="69" description="linearised ball stiffness k_b at the preload" causality="calculatedParameter" variability="fixed" initial="calculated" unit="N/m"/>
    <Float64 name="derived.cage_ratio" valueReference="70" description="cage speed over shaft speed κ_c" causality="calculatedParameter" variability="fixed" initial="calculated" unit="1"/>
    <Float64 name="derived.rotor_mass" valueReference="71" description="rotor mass m = m_s + m_p, composed from shaft.* and blade.*" causality="calculatedParameter" variability="fixed" initial="calculated" unit="kg"/>
    <Float64 name="derived.first_moment_x" valueReference="72" description="axial first moment S_x = m_s x_s + m_p d about O" causality="calculatedParameter" variability="fixed" initial="calculated" unit="kg.m"/>
    <Float64 name="derived.first_moment_radial" valueReference="73" description="radial first moment m_p r about the axis, along the blade" causality="calculatedParameter" variability="fixed" initial="calculated" unit="kg.m"/>
    <Float64 name="derived.inertia_radial" valueReference="74" description="tilt inertia I₁ about the blade's radial direction, about O, composed" causality="calculatedParameter" variability="fixed" initial="calculated" unit="kg.m2"/>
    <Float64 name="derived.inertia_normal" valueReference="75" description="tilt inertia I₂ about the blade's normal direction, about O, composed" causality="calculatedParameter" variability="fixed" initial="calculated" unit="kg.m2"/>
    <Float64 name="derived.inertia_polar" valueReference="76" description="polar inertia I_p about the shaft axis, composed" causality="calculatedParameter" variability="fixed" initial="calculated" unit="kg.m2"/>
    <Float64 name="derived.natural_frequency[1]" valueReference="77" description="undamped natural frequency of linearised mode 1 (ascending)" causality="calculatedParameter" variability="fixed" initial="calculated" unit="Hz"/>
    <Float64 name="derived.natural_frequency[2]" valueReference="78" description="undamped natural frequency of linearised mode 2 (ascending)" causality="calculatedParameter" variability="fixed" initial="calculated" unit="Hz"/>
    <Float64 name="derived.natural_frequency[3]" valueReference="79" description="undamped natural frequency of linearised mode 3 (ascending)" causality="calculatedParameter" variability="fixed" initial="calculated" unit="Hz"/>
    <Float64 name="derived.natural_frequency[4]" valueReference="80" description="undamped natural frequency of linearised mode 4 (ascending)" causality="calculatedParameter" variability="fixed" initial="calculated" unit="Hz"/>
    <Float64 name="derived.natural_frequency[5]" valueReference="81" description="undamped natural frequency of linearised mode 5 (ascending)" causality="calculatedParameter" variability="fixed" initial="calculated" unit="Hz"/>
    <Float64 name="Fx_mean" valueReference="82" description="Fx averaged over the last communication step: its integral over the step (by the solver, along its own steps) divided by the step; Fx itself before the first step. A master that steps this FMU first (Gauss–Seidel) and holds it over the same step passes on the step's impulse exactly" causality="output" variability="continuous" unit="N"/>
    <Float64 name="Fy_mean" valueReference="83" description="Fy averaged over the last communication step: its integral over the step (by the solver, along its own steps) divided by the step; Fy itself before the first step. A master that steps this FMU first (Gauss–Seidel) and holds it over the same step passes on the step's impulse exactly" causality="output" variability="continuous" unit="N"/>
    <Float64 name="Fz_mean" valueReference="84" description="Fz averaged over the last communication step: its integral over the step (by the solver, along its own steps) divided by the step; Fz itself before the first step. A master that steps this FMU first (Gauss–Seidel) and holds it over the same step passes on the step's impulse exactly" causality="output" variability="continuous" unit="N"/>
    <Float64 name="Mx_mean" valueReference="85" description="Mx averaged over the last communication step: its integral over the step (by the solver, along its own steps) divided by the step; Mx itself before the first step. A master that steps this FMU first (Gauss–Seidel) and holds it over the same step passes on the step's impulse exactly" causality="output" variability="continuous" unit="N.m"/>
    <Float64 name="My_mean" valueReference="86" description="My averaged over the last communication step: its integral over the step (by the solver, along its own steps) divided by the step; My itself before the first step. A master that steps this FMU first (Gauss–Seidel) and holds it over the same step passes on the step's impulse exactly" causality="output" variability="continuous" unit="N.m"/>
    <Float64 name="Mz_mean" valueReference="87" description="Mz averaged over the last communication step: its integral over the step (by the solver, along its own steps) divided by the step; Mz itself before the first step. A master that steps this FMU first (Gauss–Seidel) and holds it over the same step passes on the step's impulse exactly" causality="output" variability="continuous" unit="N.m"/>
    <Float64 name="omega_dot" valueReference="88" description="nominal shaft acceleration ω̇_nom (used when drive.source = 0): the slope of omega's line from the instant they are set, until set again; 0 holds omega. Connect the derivative of the speed connected to omega: Mx and the imbalance's tangential load follow it, and in Model Exchange it is the only source of ω̇. A slope set by fmi2SetRealInputDerivatives after omega takes its place" causality="input" variability="continuous" unit="rad/s2" start="0"/>
    <Float64 name="shaft.velocity.x" valueReference="89" description="rate of change of the shaft's axial displacement at O (a continuous state)" causality="local" variability="continuous" initial="calculated" unit="m/s" derivative="7"/>
    <Float64 name="shaft.velocity.y" valueReference="90" description="rate of change of the shaft's radial displacement along y at O (a continuous state)" causality="local" variability="continuous" initial="calculated" unit="m/s" derivative="8"/>
    <Float64 name="shaft.velocity.z" valueReference="91" description="rate of change of the shaft's radial displacement along z at O (a continuous state)" causality="local" variability="continuous" initial="calculated" unit="m/s" derivative="9"/>
    <Float64 name="shaft.velocity.theta_y" valueReference="92" description="rate of change of the shaft's tilt about y at O (a continuous state)" causality="local" variability="continuous" initial="calculated" unit="rad/s" derivative="10"/>
    <Float64 name="shaft.velocity.theta_z" valueReference="93" description="rate of change of the shaft's tilt about z at O (a continuous state)" causality="local" variability="continuous" initial="calculated" unit="rad/s" derivative="11"/>
    <Float64 name="der(shaft.velocity.x)" valueReference="94" description="second time derivative of the shaft's axial displacement at O" causality="local" variability="continuous" initial="calculated" unit="m/s2" derivative="89"/>
    <Float64 name="der(shaft.velocity.y)" valueReference="95" description="second time derivative of the shaft's radial displacement along y at O" causality="local" variability="continuous" initial="calculated" unit="m/s2" derivative="90"/>
    <Float64 name="der(shaft.velocity.z)" valueReference="96" description="second time derivative of the shaft's radial displacement along z at O" causality="local" variability="continuous" initial="calculated" unit="m/s2" derivative="91"/>
    <Float64 name="der(shaft.velocity.theta_y)" valueReference="97" description="second time derivative of the shaft's tilt about y at O" causality="local" variability="continuous" initial="calculated" unit="rad/s2" derivative="92"/>
    <Float64 name="der(shaft.velocity.theta_z)" valueReference="98" description="second time derivative of the shaft's tilt about z at O" causality="local" variability="continuous" initial="calculated" unit="rad/s2" derivative="93"/>
  </ModelVariables>
  <ModelStructure>
    <Output valueReference="1"/>
    <Output valueReference="2"/>
    <Output valueReference="3"/>
    <Output valueReference="4"/>
    <Output valueReference="5"/>
    <Output valueReference="6"/>
    <Output valueReference="7"/>
    <Output valueReference="8"/>
    <Output valueReference="9"/>
    <Output valueReference="10"/>
    <Output valueReference="11"/>
    <Output valueReference="12"/>
    <Output valueReference="13"/>
    <Output valueReference="14"/>
    <Output valueReference="15"/>
    <Output valueReference="82"/>
    <Output valueReference="83"/>
    <Output valueReference="84"/>
    <Output valueReference="85"/>
    <Output valueReference="86"/>
    <Output valueReference="87"/>
    <ContinuousStateDerivative valueReference="13"/>
    <ContinuousStateDerivative valueReference="89"/>
    <ContinuousStateDerivative valueReference="90"/>
    <ContinuousStateDerivative valueReference="91"/>
    <ContinuousStateDerivative valueReference="92"/>
    <ContinuousStateDerivative valueReference="93"/>
    <ContinuousStateDerivative valueReference="94"/>
    <ContinuousStateDerivative valueReference="95"/>
    <ContinuousStateDerivative valueReference="96"/>
    <ContinuousStateDerivative valueReference="97"/>
    <ContinuousStateDerivative valueReference="98"/>
    <InitialUnknown valueReference="1"/>
    <InitialUnknown valueReference="2"/>
    <InitialUnknown valueReference="3"/>
    <InitialUnknown valueReference="4"/>
    <InitialUnknown valueReference="5"/>
    <InitialUnknown valueReference="6"/>
    <InitialUnknown valueReference="7"/>
    <InitialUnknown valueReference="8"/>
    <InitialUnknown valueReference="9"/>
    <InitialUnknown valueReference="10"/>
    <InitialUnknown valueReference="11"/>
    <InitialUnknown valueReference="12"/>
    <InitialUnknown valueReference="13"/>
    <InitialUnknown valueReference="14"/>
    <InitialUnknown valueReference="15"/>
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
    <InitialUnknown valueReference="82"/>
    <InitialUnknown valueReference="83"/>
    <InitialUnknown valueReference="84"/>
    <InitialUnknown valueReference="85"/>
    <InitialUnknown valueReference="86"/>
    <InitialUnknown valueReference="87"/>
    <InitialUnknown valueReference="89"/>
    <InitialUnknown valueReference="90"/>
    <InitialUnknown valueReference="91"/>
    <InitialUnknown valueReference="92"/>
    <InitialUnknown valueReference="93"/>
    <InitialUnknown valueReference="94"/>
    <InitialUnknown valueReference="95"/>
    <InitialUnknown valueReference="96"/>
    <InitialUnknown valueReference="97"/>
    <InitialUnknown valueReference="98"/>
  </ModelStructure>
</fmiModelDescription>
