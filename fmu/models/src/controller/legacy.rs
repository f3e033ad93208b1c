//! Reading FMU states serialized by the controller's earlier interfaces. The first
//! ([`GUID_V1`]) had no `F_meas` input, no `options.force_*` parameters and no
//! force-correction integral in its law state. An old state is today's with those at their
//! start values (`force_feedback = estimate`, under which the integral stays 0), so the
//! upgraded controller continues exactly as the first interface would have. The second had
//! no off-grid communication points; the third differs from today's only in variabilities.

use super::guid::{GUID_V1, GUID_V2, GUID_V3};
use super::model::ControllerFmu;
use super::state::{ControllerState, RunState};
use super::variables::NEW_IN_V3;
use crate::adapter::Saved;
use amsim_controller::closed_loop::ControllerOutput;
use amsim_controller::law::LawState;
use amsim_controller::observer::ObserverState;
use amsim_controller::signals::Command;
use amsim_fmi2::snapshot::{decode_payload, Snapshot};
use amsim_fmi2::ModelError;
use serde::Deserialize;

/// The settable variables of the first interface, in its table order (its parameters, then
/// its inputs).
pub const V1_SETTABLE: &[&str] = &[
    "simulation.h",
    "controller",
    "external_references",
    "plant.m",
    "plant.g",
    "plant.ix",
    "plant.iy",
    "plant.iz",
    "plant.kt",
    "plant.l",
    "reference.x_d",
    "reference.y_d",
    "reference.z_d",
    "reference.psi_d",
    "reference.force_start",
    "reference.force_rate",
    "reference.force_max",
    "observer.eta1",
    "observer.eta2",
    "observer.eta3",
    "observer.eta4",
    "options.switching",
    "options.surface_derivative",
    "options.angle_inversion",
    "options.desired_rate",
    "options.rate_filter_tau",
    "options.u4_scaling",
    "options.eso_input",
    "cngftsm.position.lambda",
    "cngftsm.position.gamma",
    "cngftsm.position.alpha",
    "cngftsm.position.beta",
    "cngftsm.position.p",
    "cngftsm.position.q",
    "cngftsm.position.epsilon",
    "cngftsm.attitude.lambda",
    "cngftsm.attitude.gamma",
    "cngftsm.attitude.alpha",
    "cngftsm.attitude.beta",
    "cngftsm.attitude.p",
    "cngftsm.attitude.q",
    "cngftsm.attitude.epsilon",
    "cnsm.b",
    "cnsm.p",
    "cnsm.q",
    "cpid.position.kp",
    "cpid.position.ki",
    "cpid.position.kd",
    "cpid.attitude.kp",
    "cpid.attitude.ki",
    "cpid.attitude.kd",
    "ibc.position.c1",
    "ibc.position.c2",
    "ibc.position.lambda1",
    "ibc.attitude.c1",
    "ibc.attitude.c2",
    "ibc.attitude.lambda1",
    "x",
    "y",
    "z",
    "phi",
    "theta",
    "psi",
    "vx",
    "vy",
    "vz",
    "p",
    "q",
    "r",
    "x_d",
    "y_d",
    "z_d",
    "psi_d",
    "F_d_ref",
    "dF_d_ref",
    "force_mode",
];

/// The first interface's observer and law state (no force-correction integral).
#[derive(Debug, Clone, Copy, Deserialize)]
struct StackV1 {
    channels: [[f64; 2]; 6],
    observer_started: bool,
    integral: [f64; 6],
    prev_desired: [f64; 3],
    desired_rate: [f64; 3],
    law_started: bool,
    tilt_guard_hits: u64,
}

impl StackV1 {
    fn upgrade(self) -> (ObserverState, LawState) {
        let observer = ObserverState {
            channels: self.channels,
            started: self.observer_started,
        };
        let law = LawState {
            integral: self.integral,
            prev_desired: self.prev_desired,
            desired_rate: self.desired_rate,
            started: self.law_started,
            tilt_guard_hits: self.tilt_guard_hits,
            force_integral: 0.0,
        };
        (observer, law)
    }
}

#[derive(Debug, Clone, Deserialize)]
struct RunV1 {
    k: u64,
    applied: Command,
    stack: StackV1,
    base: StackV1,
    published: Option<ControllerOutput>,
}

#[derive(Debug, Clone, Deserialize)]
struct ControllerStateV1 {
    start_time: f64,
    inputs_changed: bool,
    run: Option<RunV1>,
}

/// Upgrade a first-interface payload.
pub fn upgrade_v1(payload: &[u8]) -> Result<Snapshot<Saved<ControllerState>>, ModelError> {
    let old: Snapshot<ControllerStateV1> =
        decode_payload(payload).map_err(|source| ModelError::Upgrade {
            guid: GUID_V1,
            source,
        })?;
    let values = crate::upgrade::values_by_name::<ControllerFmu>(V1_SETTABLE, old.values)?;
    Ok(Snapshot {
        lifecycle: old.lifecycle,
        values,
        last_successful_time: old.last_successful_time,
        model: Saved {
            start_time: old.model.start_time,
            model: ControllerState {
                inputs_changed: old.model.inputs_changed,
                run: old.model.run.map(|r| RunState {
                    k: r.k,
                    applied: r.applied,
                    stack: r.stack.upgrade(),
                    base: r.base.upgrade(),
                    published: r.published,
                    off_grid: None,
                }),
            },
        },
    })
}

/// The second interface's running loop (no off-grid communication point).
#[derive(Debug, Clone, Deserialize)]
struct RunV2 {
    k: u64,
    applied: Command,
    stack: (ObserverState, LawState),
    base: (ObserverState, LawState),
    published: Option<ControllerOutput>,
}

#[derive(Debug, Clone, Deserialize)]
struct ControllerStateV2 {
    start_time: f64,
    inputs_changed: bool,
    run: Option<RunV2>,
}

/// Upgrade a second-interface payload: its settable variables were today's without
/// [`NEW_IN_V3`] (which take their start values), and its communication
/// points were always samples.
pub fn upgrade_v2(payload: &[u8]) -> Result<Snapshot<Saved<ControllerState>>, ModelError> {
    use amsim_fmi2::VariableTable;
    let old: Snapshot<ControllerStateV2> =
        decode_payload(payload).map_err(|source| ModelError::Upgrade {
            guid: GUID_V2,
            source,
        })?;
    let v2_names: Vec<&str> = ControllerFmu::variables()
        .iter()
        .filter(|v| crate::upgrade::settable_start(&v.access).is_some())
        .map(|v| v.name)
        .filter(|n| !NEW_IN_V3.contains(n))
        .collect();
    let values = crate::upgrade::values_by_name::<ControllerFmu>(&v2_names, old.values)?;
    Ok(Snapshot {
        lifecycle: old.lifecycle,
        values,
        last_successful_time: old.last_successful_time,
        model: Saved {
            start_time: old.model.start_time,
            model: ControllerState {
                inputs_changed: old.model.inputs_changed,
                run: old.model.run.map(|r| RunState {
                    k: r.k,
                    applied: r.applied,
                    stack: r.stack,
                    base: r.base,
                    published: r.published,
                    off_grid: None,
                }),
            },
        },
    })
}

/// Upgrade a third-interface payload ([`GUID_V3`]): the same settable variables in the
/// same order and the same state layout as today's; only the law gains, `reference.*` and
/// `options.force_kp/ki` were `fixed` instead of `tunable`.
pub fn upgrade_v3(payload: &[u8]) -> Result<Snapshot<Saved<ControllerState>>, ModelError> {
    decode_payload(payload).map_err(|source| ModelError::Upgrade {
        guid: GUID_V3,
        source,
    })
}
