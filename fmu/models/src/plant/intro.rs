//! The introduction of `amsim_plant.fmu`'s `documentation/index.html` (the variable table
//! follows, generated from the variable table, with each parameter's variability and bounds).

/// Introduction of `amsim_plant.fmu`.
pub const INTRO: &str = r#"<h2>What it is</h2>
<p>The 6-DoF aerial-manipulator plant of amsim (MODEL.md §1–§2): RK4 with
<code>simulation.substeps</code> per period <code>simulation.h</code>, the disturbance profile
selected by <code>disturbance.profile</code> (the paper's eq. 29 by default).</p>
<h2>Wiring</h2>
<p>Outputs <code>x … r</code> go to <code>amsim_controller</code>'s inputs of the same names, its
outputs <code>U1 … U4</code> to the inputs here. <code>Dx_m … L_psi</code> are the true
disturbances the controller's observers estimate; <code>F</code> is the contact force as the
paper reports it, <code>Fx_thrust</code> the physical horizontal thrust (direct feedthrough from
U1).</p>
<h2>Stepping</h2>
<p>Any positive communication step (inputs held over it): the plant integrates to the exact
communication point, cutting the step at the samples t<sub>k</sub> = k·h (a whole period is the
in-process RK4 period; a part shorter than h one shorter integration). A step whose
state becomes non-finite returns <code>fmi2Discard</code> (FMI 2.0 §4.2.3): the outputs stay at
the last finite period, <code>fmi2GetRealStatus(fmi2LastSuccessfulTime)</code> is its time,
<code>fmi2GetBooleanStatus(fmi2Terminated)</code> is true and the logged message says why; only
<code>fmi2Terminate</code>, <code>fmi2Reset</code>, getters and <code>fmi2SetFMUstate</code>
remain.</p>"#;
