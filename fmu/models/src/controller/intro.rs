//! The introduction of `amsim_controller.fmu`'s `documentation/index.html` (the variable table
//! follows, generated from the variable table, with each parameter's variability and bounds).

/// Introduction of `amsim_controller.fmu`.
pub const INTRO: &str = concat!(
    r#"<h2>What it is</h2>
<p>The sampled controller of amsim (MODEL.md §4–§7): the position and attitude extended state
observers and the control law selected by <code>controller</code> ("#,
    amsim_controller::law_text!(paper_label),
    " by default; ",
    amsim_controller::law_text!(other_labels, ", "),
    r#"). Every gain and every [option] of MODEL.md is a parameter. The law gains, the
<code>reference.*</code> set-points (the force set-point is <code>reference.force_max</code>) and
<code>options.force_kp/ki</code> are tunable: set between steps, a new value acts from the next
sample, the controller continuing from the same observer and law state. The others, among them
the observer gains (they feed the observer's precomputed matrix exponential), are fixed: set
them before <code>fmi2ExitInitializationMode</code>.</p>
<h2>Wiring</h2>
<p>Inputs <code>x … r</code> carry the names of <code>amsim_plant</code>'s outputs and outputs
<code>U1 … U4</code> those of its inputs: connect by name. With
<code>external_references = false</code> (default) the references are the paper's (the
<code>reference.*</code> parameters), so a pure wiring of the two FMUs reproduces the study; set it
to true to drive <code>x_d, y_d, z_d, psi_d, F_d_ref, dF_d_ref, force_mode</code> from outside.</p>
<h2>Sampling</h2>
<p>The controller samples at t<sub>k</sub> = k·h (h = <code>simulation.h</code>) whatever the
communication step: <code>fmi2DoStep(t, Δ)</code> runs every sample with t ≤ t<sub>k</sub> &lt; t + Δ
from the inputs set at t, and between samples the outputs hold the last sample's. At
t<sub>k</sub> the outputs are the command of sample k, with direct feedthrough from the inputs
(declared in ModelStructure): they are computed on first read and recomputed if inputs change
before the next read. <code>fmi2DoStep</code> commits the sample that was last read. A
Gauss-Seidel master (set plant outputs → read controller → set plant inputs → step both at h)
reproduces the in-process loop bit for bit; a Jacobi master (libcosim's fixed-step algorithm)
gives one sample (h) of measurement delay.</p>
<h2>Errors</h2>
<p>Unknown value references, wrong types, non-finite inputs, parameters out of range, a fixed
parameter set after initialization, a step not at the controller's time or over
<code>fmu.max_samples_per_step</code> samples, and reading a non-finite command return
<code>fmi2Error</code> with a logged message naming the variable; the instance is then in the
error state until <code>fmi2Reset</code> or <code>fmi2SetFMUstate</code>. A step whose command
is non-finite returns <code>fmi2Discard</code>: the sample is not committed,
<code>fmi2GetBooleanStatus(fmi2Terminated)</code> is true and the logged message says why.</p>"#
);
