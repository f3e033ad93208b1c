//! The observer node: measurement in, estimates out (MODEL.md §7 step 2), with exactly the
//! call the in-process loop makes (`Observer::update(meas, applied)`).

use super::context::Context;
use super::event_loop::{Flow, Node};
use crate::clock::now_ns;
use crate::error::{IpcError, Result};
use crate::payload::{check_layout, EstimateMsg, MeasurementMsg, LAYOUT_VERSION};
use crate::role::Role;
use crate::services::{Intake, Outlet, ESTIMATE, MEASUREMENT};
use amsim_controller::observer::Observer;

/// The observer role.
pub struct ObserverNode {
    intake: Intake<MeasurementMsg>,
    outlet: Outlet<EstimateMsg>,
    observer: Observer,
}

impl Node for ObserverNode {
    const ROLE: Role = Role::Observer;
    const WAITING_FOR: &'static str = "measurement from the plant";
    type Input = MeasurementMsg;

    fn open(ctx: &Context) -> Result<Self> {
        let intake = Intake::<MeasurementMsg>::open(&ctx.node, MEASUREMENT)?;
        let outlet = Outlet::<EstimateMsg>::open(&ctx.node, ESTIMATE)?;
        // The one call into the controller crate to build the role's state.
        let observer = Observer::from_scenario(&ctx.scenario);
        Ok(Self {
            intake,
            outlet,
            observer,
        })
    }

    fn poll(&mut self) -> Result<Option<MeasurementMsg>> {
        let m = self.intake.take()?;
        if let Some(m) = &m {
            check_layout("the measurement", m.layout).map_err(|what| IpcError::Protocol {
                role: Role::Observer,
                from: Role::Plant,
                what,
            })?;
        }
        Ok(m)
    }

    fn on_input(&mut self, m: MeasurementMsg) -> Result<Flow> {
        let recv = now_ns();
        // The one call into the controller crate per sample.
        let est = self.observer.update(&m.measurement(), &m.applied.into());
        self.outlet.send(EstimateMsg {
            layout: LAYOUT_VERSION,
            _pad: 0,
            k: m.k,
            t: m.t,
            d_m: est.d_m,
            l: est.l,
            meas_sent_ns: m.sent_ns,
            obs_recv_ns: recv,
            sent_ns: now_ns(),
        })?;
        Ok(Flow::next(m.k + 1))
    }
}
