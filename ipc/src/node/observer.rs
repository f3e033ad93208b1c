//! The observer node: measurement in, estimates out (MODEL.md §7 step 2), with exactly the
//! call the in-process loop makes (`Observer::update(meas, applied)`).

use super::Context;
use crate::clock::now_ns;
use crate::error::{IpcError, Result};
use crate::payload::{EstimateMsg, MeasurementMsg};
use crate::services::{Intake, Outlet, ESTIMATE, MEASUREMENT};
use crate::spec::Role;
use amsim_controller::observer::Observer;
use std::time::Instant;

/// Run the observer until the orchestrator stops it or its watchdog fires.
pub fn run(ctx: &mut Context) -> Result<()> {
    let intake = Intake::<MeasurementMsg>::open(&ctx.node, MEASUREMENT)?;
    let outlet = Outlet::<EstimateMsg>::open(&ctx.node, ESTIMATE)?;
    let mut observer = Observer::from_scenario(&ctx.scenario);
    if ctx.handshake()?.is_none() {
        return Ok(());
    }
    let watchdog = ctx.watchdog();
    let mut last_input = Instant::now();
    let mut done = 0;
    loop {
        while let Some(m) = intake.take()? {
            let recv = now_ns();
            let est = observer.update(&m.measurement(), &m.applied.into());
            outlet.send(EstimateMsg {
                k: m.k,
                t: m.t,
                d_m: est.d_m,
                l: est.l,
                meas_sent_ns: m.sent_ns,
                obs_recv_ns: recv,
                sent_ns: now_ns(),
            })?;
            done = m.k + 1;
            ctx.set_done(done);
            last_input = Instant::now();
        }
        if ctx.should_stop() {
            return Ok(());
        }
        let silent = last_input.elapsed();
        if silent >= watchdog {
            return Err(IpcError::Watchdog {
                role: Role::Observer,
                waiting_for: "measurement from the plant",
                timeout_ms: watchdog.as_millis() as u64,
                after: done,
            });
        }
        ctx.inbox.wait(watchdog - silent)?;
    }
}
