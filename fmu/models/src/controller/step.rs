//! The controller's sampling (see the `controller` module docs): the output of the current
//! sample computed on demand from the inputs, committing it, and `fmi2DoStep` over any
//! communication step.

use super::model::{ControllerFmu, Run};
use super::model::{F_MEAS, MEAS, REFS};
use super::state::OffGrid;
use crate::params;
use crate::timing::{first_sample_from, is_one_period, is_sample, near, position_of};
use amsim_controller::closed_loop::ControllerOutput;
use amsim_controller::signals::{Measurement, ReferenceSample};
use amsim_fmi2::ModelError;
use amsim_plant::State;

/// The output for the current sample (computed on demand, see the module docs); an error if
/// it is not finite.
#[inline]
pub(crate) fn output(m: &mut ControllerFmu) -> Result<&ControllerOutput, ModelError> {
    // Parameters set since the last read apply first (a retune marks the inputs changed).
    let (run, inputs) = m.running_with_inputs()?;
    let held = run.off_grid.is_some();
    let cached = held || (!inputs.inputs_changed && run.published.is_some());
    if !cached {
        compute(m)?;
    }
    let (run, _) = m.started()?;
    let run: &Run = run;
    match run {
        // Between samples: the last committed sample's output (always finite).
        Run {
            off_grid: Some(o), ..
        } if held => Ok(&o.held),
        Run {
            published: Some(o),
            published_finite: true,
            ..
        } => Ok(o),
        r => Err(ModelError::NonFinite {
            what: r.divergence(),
        }),
    }
}

fn compute(m: &mut ControllerFmu) -> Result<(), ModelError> {
    let (run, inputs) = m.running_with_inputs()?;
    if run.published.is_some() {
        run.stack.restore(&run.base);
    } else {
        run.base = run.stack.snapshot();
    }
    let meas = Measurement {
        t: run.k as f64 * run.h,
        state: State(std::array::from_fn(|i| inputs.real[MEAS + i])),
        force: inputs.real[F_MEAS],
    };
    let out = if run.external {
        let refs: [f64; 6] = std::array::from_fn(|i| inputs.real[REFS + i]);
        let reference = ReferenceSample {
            pos: [refs[0], refs[1], refs[2]],
            psi: refs[3],
            force: refs[4],
            force_rate: refs[5],
            force_mode: inputs.force_mode,
        };
        run.stack
            .sample_with_reference(&meas, &run.applied, reference)
    } else {
        run.stack.sample(&meas, &run.applied)
    };
    run.published_finite = all_finite(&out);
    run.published = Some(out);
    inputs.inputs_changed = false;
    Ok(())
}

/// Commit the current sample (the published output, or one computed now from the inputs)
/// and move to the next; a non-finite sample is not committed.
#[inline]
fn commit(m: &mut ControllerFmu) -> Result<ControllerOutput, ModelError> {
    if m.run().is_some_and(|r| r.published.is_none()) {
        compute(m)?;
    }
    // `compute` leaves the loop built (it fails otherwise), so this does not rebuild.
    let (run, inputs) = m.started()?;
    let out = match (&run.published, run.published_finite) {
        (Some(o), true) => *o,
        // The sample is not committed: the controller stays at t_k.
        _ => {
            return Err(ModelError::Diverged {
                what: run.divergence(),
                t: run.k as f64 * run.h,
                source: None,
            })
        }
    };
    run.applied = out.command;
    run.k += 1;
    run.published = None;
    inputs.inputs_changed = false;
    Ok(out)
}

/// Output `tilt_guard_hits`: the samples so far whose tilt hit the guard.
pub(crate) fn tilt_guard_hits(m: &mut ControllerFmu) -> Result<i32, ModelError> {
    output(m)?;
    let run = m.running()?;
    Ok(run
        .stack
        .law()
        .snapshot()
        .tilt_guard_hits
        .min(i32::MAX as u64) as i32)
}

/// `fmi2DoStep(t, step)`: one sample from a sample over exactly h, else every sample k with
/// t ≤ t_k < t + step, then hold.
pub(crate) fn do_step(m: &mut ControllerFmu, t: f64, step: f64) -> Result<(), ModelError> {
    let run = m.running()?;
    let (h, k) = (run.h, run.k);
    let here = match &run.off_grid {
        None => is_sample(t, h, k),
        Some(o) => near(t, o.t, h),
    };
    if !here {
        return Err(ModelError::CommunicationPoint {
            model: "controller",
            got: t,
            expected: run.off_grid.as_ref().map_or(k as f64 * h, |o| o.t),
            sample: k,
        });
    }
    if run.off_grid.is_none() && is_one_period(step, h) {
        commit(m)?;
        return Ok(());
    }
    // Any other step: every sample k with t ≤ t_k < t + step, then hold.
    let end = t + step;
    let end_k = first_sample_from(end, h).ok_or_else(|| ModelError::StepSize {
        got: step,
        rule: format!("from t = {t} s ends beyond the controller's sample counter"),
    })?;
    let count = end_k.saturating_sub(k);
    params::check_max_samples(m, count, step)?;
    let mut last = None;
    for _ in 0..count {
        last = Some(commit(m)?);
    }
    let (run, _) = m.started()?;
    let on_grid = position_of(end, h).is_some_and(|(j, off)| off == 0.0 && j == run.k);
    run.off_grid = if on_grid {
        None
    } else {
        let held = match (last, run.off_grid.take()) {
            (Some(o), _) => o,
            (None, Some(o)) => o.held,
            // A step shorter than the tolerance from a sample: still at that sample.
            (None, None) => return Ok(()),
        };
        Some(OffGrid { t: end, held })
    };
    Ok(())
}

/// Whether the command and every diagnostic are finite (`x · 0` is 0 exactly for finite `x`).
/// Plain array loops: a chained iterator compiles to a jump table per element here.
#[inline]
pub(crate) fn all_finite(o: &ControllerOutput) -> bool {
    let c = &o.command;
    let e = &o.estimates;
    let d = &o.diagnostics;
    let mut acc = d.phi_d * 0.0 + d.theta_d * 0.0;
    for v in c.u {
        acc += v * 0.0;
    }
    for v in c.virt {
        acc += v * 0.0;
    }
    for v in e.d_m {
        acc += v * 0.0;
    }
    for v in e.l {
        acc += v * 0.0;
    }
    for v in d.s {
        acc += v * 0.0;
    }
    acc == 0.0
}

impl Run {
    #[cold]
    fn divergence(&self) -> String {
        const NAMES: [&str; 4] = ["U1", "U2", "U3", "U4"];
        let t = self.k as f64 * self.h;
        let Some(o) = &self.published else {
            return format!("no output computed at t = {t} s");
        };
        match o.command.u.iter().position(|v| !v.is_finite()) {
            Some(i) => format!(
                "the controller diverged at t = {t} s: {} = {} (check the measured state inputs)",
                NAMES[i], o.command.u[i]
            ),
            None => {
                format!("the controller diverged at t = {t} s: a diagnostic output is non-finite")
            }
        }
    }
}
