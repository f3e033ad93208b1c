//! The plant's computed outputs at the current communication point: the sensed state, the
//! true disturbances and contact force, the paper's force estimate and the horizontal thrust.

use super::model::PlantFmu;
use amsim_controller::closed_loop::Truth;
use amsim_fmi2::ModelError;
use amsim_plant::dynamics::thrust_x;

/// The state the sensors report at the current time (the true state without noise).
pub(crate) fn measured(m: &mut PlantFmu) -> Result<[f64; 12], ModelError> {
    let run = m.running()?;
    Ok(run.stack.measure_between(run.k, run.offset).state.0)
}

/// The truth (disturbances, contact force, sensor reading), computed once per
/// communication point.
pub(crate) fn truth(m: &mut PlantFmu) -> Result<Truth, ModelError> {
    let run = m.running()?;
    match run.truth {
        Some((k, off, t)) if k == run.k && off == run.offset.to_bits() => Ok(t),
        _ => {
            let t = run.stack.truth_between(run.k, run.offset);
            run.truth = Some((run.k, run.offset.to_bits(), t));
            Ok(t)
        }
    }
}

/// The external attitude disturbance of axis `j` alone.
pub(crate) fn external_attitude(m: &mut PlantFmu, j: usize) -> Result<f64, ModelError> {
    let run = m.running()?;
    let t = run.stack.time(run.k) + run.offset;
    Ok(run.stack.plant_mut().disturbance_at(t)[3 + j])
}

/// The paper's force estimate m g tan θ (output `F`).
pub(crate) fn contact_force(m: &mut PlantFmu) -> Result<f64, ModelError> {
    let run = m.running()?;
    let p = run.stack.plant().params();
    Ok(p.m * p.g * amsim_plant::maths::tan(run.stack.plant().state().0[4]))
}

/// The horizontal thrust with the current input U1 (output `Fx_thrust`).
pub(crate) fn thrust_x_now(m: &mut PlantFmu) -> Result<f64, ModelError> {
    let u1 = m.inputs().u[0];
    let run = m.running()?;
    Ok(thrust_x(u1, run.stack.plant().state().angles()))
}
