//! The plant's `fmi2DoStep` (see the `plant` module docs): whole RK4 periods on the grid, any
//! other step cut at the sample boundaries, a diverging part not kept.

use super::model::{PlantFmu, Run};
use crate::params;
use crate::timing::{is_sample, near, periods_of, position_of};
use amsim_controller::signals::Command;
use amsim_fmi2::ModelError;
use amsim_plant::State;

impl Run {
    /// Integrate the part [t_k + offset, t_k + to] of the current sample period (`to == h`
    /// ends it: the plant moves to the next sample). A divergence keeps the state (and the
    /// held sensor reading and rotor states) from before the part.
    fn part(&mut self, offset: f64, to: f64, cmd: &Command) -> Result<(), ModelError> {
        let h = self.stack.h();
        let dt = if offset == 0.0 { to } else { to - offset };
        let before: State = *self.stack.plant().state();
        let hold = self.stack.sensor_hold();
        let rotors = self.stack.plant().rotor_thrusts();
        if let Err(d) = self.stack.advance_part(self.k, offset, dt, cmd) {
            self.stack.plant_mut().set_state(before);
            self.stack.set_sensor_hold(hold);
            if let Some(r) = rotors {
                self.stack.plant_mut().set_rotor_thrusts(r);
            }
            return Err(ModelError::Diverged {
                what: "the plant diverged".to_string(),
                t: self.stack.time(self.k) + offset,
                source: Some(Box::new(d)),
            });
        }
        if to == h {
            self.k += 1;
            self.offset = 0.0;
        } else {
            self.offset = to;
        }
        Ok(())
    }
}

/// `fmi2DoStep(t, step)` with the inputs U1–U4 held.
pub(crate) fn do_step(m: &mut PlantFmu, t: f64, step: f64) -> Result<(), ModelError> {
    let u = m.inputs().u;
    let run = m.running()?;
    let h = run.stack.h();
    let now = run.stack.time(run.k) + run.offset;
    let here = if run.offset == 0.0 {
        is_sample(t, h, run.k)
    } else {
        near(t, now, h)
    };
    if !here {
        return Err(ModelError::CommunicationPoint {
            model: "plant",
            got: t,
            expected: now,
            sample: run.k,
        });
    }
    let whole = if run.offset != 0.0 {
        None
    } else if step == h {
        Some(1)
    } else {
        periods_of(step, h)
    };
    let cmd = Command { u, virt: [0.0; 3] };
    if let Some(n) = whole {
        // On the grid, whole periods: the in-process loop's own steps.
        if n > 1 {
            params::check_max_samples(m, n, step)?;
        }
        let (run, _) = m.started()?;
        for _ in 0..n {
            run.part(0.0, h, &cmd)?;
        }
        return Ok(());
    }
    // Any other step: to the exact communication point t + step, cut at the samples.
    let (end_k, end_offset) = position_of(t + step, h).ok_or_else(|| ModelError::StepSize {
        got: step,
        rule: format!("from t = {t} s ends beyond the plant's sample counter"),
    })?;
    let periods = end_k.saturating_sub(run.k) + u64::from(end_offset > 0.0);
    params::check_max_samples(m, periods, step)?;
    let (run, _) = m.started()?;
    while run.k < end_k {
        run.part(run.offset, h, &cmd)?;
    }
    if end_offset > run.offset {
        run.part(run.offset, end_offset, &cmd)?;
    }
    Ok(())
}
