//! The controller node: measurement and estimates in, command out (MODEL.md §7 step 3), with
//! the composition the in-process loop uses (`ControllerStack::control`: the scenario's
//! references, then the law on the measurement and the observer node's estimates).

use super::Context;
use crate::clock::now_ns;
use crate::error::{IpcError, Result};
use crate::payload::{CommandMsg, EstimateMsg, MeasurementMsg};
use crate::services::{Intake, Outlet, COMMAND, ESTIMATE, MEASUREMENT};
use crate::spec::{Mode, Role};
use amsim_controller::ControllerStack;
use std::time::Instant;

/// Measurements kept while their estimates are on the way.
const RING: usize = 16;

/// Run the controller until the orchestrator stops it or its watchdog fires.
pub fn run(ctx: &mut Context) -> Result<()> {
    let meas_in = Intake::<MeasurementMsg>::open(&ctx.node, MEASUREMENT)?;
    let est_in = Intake::<EstimateMsg>::open(&ctx.node, ESTIMATE)?;
    let outlet = Outlet::<CommandMsg>::open(&ctx.node, COMMAND)?;
    let mut stack = ControllerStack::from_scenario(&ctx.scenario, ctx.spec.controller);
    if ctx.handshake()?.is_none() {
        return Ok(());
    }
    let lockstep = ctx.spec.mode == Mode::Lockstep;
    let watchdog = ctx.watchdog();
    let mut ring: [Option<MeasurementMsg>; RING] = [None; RING];
    let mut pending: Vec<EstimateMsg> = Vec::with_capacity(RING);
    let mut last_input = Instant::now();
    let mut done = 0;
    let mut skipped = 0u64;
    let drain = |ring: &mut [Option<MeasurementMsg>; RING]| -> Result<()> {
        while let Some(m) = meas_in.take()? {
            ring[(m.k % RING as u64) as usize] = Some(m);
        }
        Ok(())
    };
    loop {
        drain(&mut ring)?;
        pending.clear();
        while let Some(e) = est_in.take()? {
            pending.push(e);
        }
        if !lockstep && pending.len() > 1 {
            // Realtime: only the newest estimate matters; older ones are already late.
            skipped += pending.len() as u64 - 1;
            pending.drain(..pending.len() - 1);
        }
        for est in &pending {
            let recv = now_ns();
            let slot = (est.k % RING as u64) as usize;
            if ring[slot].is_none_or(|m| m.k != est.k) {
                drain(&mut ring)?; // the measurement may have landed after the first drain
            }
            if lockstep && ring[slot].is_none_or(|m| m.k != est.k) {
                // The plant hands a measurement to its subscribers one after the other, so the
                // observer's estimate can overtake the controller's copy (seen once in
                // 200 000 samples). That copy is in flight and no wake-up announces it: yield
                // to the plant until it lands, bounded by the watchdog.
                let since = Instant::now();
                while ring[slot].is_none_or(|m| m.k != est.k) && since.elapsed() < watchdog {
                    std::thread::yield_now();
                    drain(&mut ring)?;
                }
            }
            let Some(m) = ring[slot].filter(|m| m.k == est.k) else {
                if lockstep {
                    return Err(IpcError::Watchdog {
                        role: Role::Controller,
                        waiting_for: "the measurement that matches the observer's estimate",
                        timeout_ms: watchdog.as_millis() as u64,
                        after: est.k,
                    });
                }
                skipped += 1;
                continue;
            };
            let out = stack.control(&m.measurement(), est.estimates());
            let mut msg = CommandMsg::new(est.k, est.t, &out, est);
            msg.ctl_recv_ns = recv;
            msg.sent_ns = now_ns();
            outlet.send(msg)?;
            done = est.k + 1;
            ctx.set_done(done);
            last_input = Instant::now();
        }
        if ctx.should_stop() {
            if skipped > 0 {
                tracing::info!(skipped, "controller skipped stale estimates");
            }
            return Ok(());
        }
        let silent = last_input.elapsed();
        if silent >= watchdog {
            return Err(IpcError::Watchdog {
                role: Role::Controller,
                waiting_for: "estimate from the observer",
                timeout_ms: watchdog.as_millis() as u64,
                after: done,
            });
        }
        ctx.inbox.wait(watchdog - silent)?;
    }
}
