//! The controller node: measurement and estimates in, command out (MODEL.md §7 step 3), with
//! the composition the in-process loop uses (`ControllerStack::control`: the scenario's
//! references, then the law on the measurement and the observer node's estimates).
//!
//! Its input is a pair: the observer's estimate of sample k (which wakes it) and the plant's
//! measurement of the same sample (kept in a small ring by sample index).
//!
//! With a controller FMU in the run spec, the FMU is the law (amsim_fmu_cosim's
//! `FmuController`, the in-process master's step): measurement, references and the observer
//! node's estimates set, the command read, sent, then `fmi2DoStep` commits the sample.

use super::context::Context;
use super::event_loop::{Flow, Node};
use crate::clock::now_ns;
use crate::error::{IpcError, Result};
use crate::payload::{check_layout, CommandMsg, EstimateMsg, MeasurementMsg};
use crate::role::Role;
use crate::services::{Intake, Outlet, COMMAND, ESTIMATE, MEASUREMENT};
use crate::spec::Mode;
use amsim_controller::reference::ReferenceConfig;
use amsim_controller::ControllerStack;
use amsim_fmu_cosim::FmuController;
use std::collections::VecDeque;
use std::time::{Duration, Instant};

/// Measurements kept while their estimates are on the way.
const RING: usize = 16;

/// The estimate of a sample, the measurement of the same sample, and when the controller
/// took the estimate (ns).
pub type Matched = (MeasurementMsg, EstimateMsg, u64);

/// What computes the command.
enum Law {
    /// amsim's law.
    Native(Box<ControllerStack>),
    /// A controller FMU and how it is stepped.
    Fmu(Box<FmuController>, FmuClock),
}

/// The scenario's references and timing of a controller FMU, and the sample it is at.
struct FmuClock {
    reference: ReferenceConfig,
    intervals: u64,
    h: f64,
    /// The sample the FMU's time is at (it has committed every sample before).
    next: u64,
}

/// The controller role.
pub struct ControllerNode {
    meas_in: Intake<MeasurementMsg>,
    est_in: Intake<EstimateMsg>,
    outlet: Outlet<CommandMsg>,
    law: Law,
    lockstep: bool,
    watchdog: Duration,
    ring: [Option<MeasurementMsg>; RING],
    pending: VecDeque<EstimateMsg>,
    /// Realtime: estimates dropped because a newer one was there, or their measurement was.
    skipped: u64,
}

impl Node for ControllerNode {
    const ROLE: Role = Role::Controller;
    const WAITING_FOR: &'static str = "estimate from the observer";
    type Input = Matched;

    fn open(ctx: &Context) -> Result<Self> {
        let meas_in = Intake::<MeasurementMsg>::open(&ctx.node, MEASUREMENT)?;
        let est_in = Intake::<EstimateMsg>::open(&ctx.node, ESTIMATE)?;
        let outlet = Outlet::<CommandMsg>::open(&ctx.node, COMMAND)?;
        // The one call into the controller crate (or the FMU side) to build the role's state.
        let law = match super::fmu::open(ctx)? {
            Some(fmu) => Law::Fmu(
                Box::new(FmuController::new(&fmu)?),
                FmuClock {
                    reference: ctx.scenario.reference.clone(),
                    intervals: ctx.scenario.intervals(),
                    h: ctx.scenario.simulation.h,
                    next: 0,
                },
            ),
            None => Law::Native(Box::new(ControllerStack::from_scenario(
                &ctx.scenario,
                ctx.spec.controller,
            ))),
        };
        Ok(Self {
            meas_in,
            est_in,
            outlet,
            law,
            lockstep: ctx.spec.mode == Mode::Lockstep,
            watchdog: ctx.watchdog(),
            ring: [None; RING],
            pending: VecDeque::with_capacity(RING),
            skipped: 0,
        })
    }

    fn poll(&mut self) -> Result<Option<Matched>> {
        loop {
            self.drain()?;
            if self.pending.is_empty() {
                while let Some(e) = self.est_in.take()? {
                    check_layout("the estimate", e.layout).map_err(|what| IpcError::Protocol {
                        role: Role::Controller,
                        from: Role::Observer,
                        what,
                    })?;
                    self.pending.push_back(e);
                }
                if !self.lockstep && self.pending.len() > 1 {
                    // Realtime: only the newest estimate matters; older ones are already late.
                    self.skipped += self.pending.len() as u64 - 1;
                    self.pending.drain(..self.pending.len() - 1);
                }
            }
            let Some(est) = self.pending.pop_front() else {
                return Ok(None);
            };
            let recv = now_ns();
            match self.measurement_of(&est)? {
                Some(m) => return Ok(Some((m, est, recv))),
                None => self.skipped += 1,
            }
        }
    }

    fn on_input(&mut self, (m, est, recv): Matched) -> Result<Flow> {
        // The one call into the controller crate per sample: the composition the in-process
        // loop uses (the scenario's references, then the law on the measurement and estimates).
        let meas = m.measurement();
        let out = match &mut self.law {
            Law::Native(stack) => stack.control(&meas, est.estimates()),
            Law::Fmu(fmu, clock) => {
                // Realtime: samples whose estimates were skipped pass with the inputs held.
                fmu.skip(clock.next, est.k, clock.h)?;
                clock.next = est.k;
                fmu.sample(&meas, clock.reference.at(meas.t), &est.estimates())?
            }
        };
        let mut msg = CommandMsg::new(est.k, est.t, &out, &est);
        msg.ctl_recv_ns = recv;
        msg.sent_ns = now_ns();
        self.outlet.send(msg)?;
        if let Law::Fmu(fmu, clock) = &mut self.law {
            // Step 4 for the controller FMU, after the command is on its way (none after the
            // last sample), at the sample's time as the in-process master steps it.
            if est.k < clock.intervals {
                fmu.commit(est.k as f64 * clock.h, clock.h)?;
                clock.next = est.k + 1;
            }
        }
        Ok(Flow::next(est.k + 1))
    }

    fn on_stop(&mut self, _done: u64) -> Result<()> {
        if self.skipped > 0 {
            tracing::info!(skipped = self.skipped, "controller skipped stale estimates");
        }
        Ok(())
    }
}

impl ControllerNode {
    /// Move the arrived measurements into the ring.
    fn drain(&mut self) -> Result<()> {
        while let Some(m) = self.meas_in.take()? {
            check_layout("the measurement", m.layout).map_err(|what| IpcError::Protocol {
                role: Role::Controller,
                from: Role::Plant,
                what,
            })?;
            self.ring[(m.k % RING as u64) as usize] = Some(m);
        }
        Ok(())
    }

    /// The measurement of the estimate's sample. Realtime: `None` if it is not there (the
    /// estimate is skipped). Lockstep: it must come — the plant hands a measurement to its
    /// subscribers one after the other, so the observer's estimate can overtake the
    /// controller's copy (seen once in 200 000 samples). That copy is in flight and no
    /// wake-up announces it: yield to the plant until it lands, bounded by the watchdog.
    fn measurement_of(&mut self, est: &EstimateMsg) -> Result<Option<MeasurementMsg>> {
        let slot = (est.k % RING as u64) as usize;
        let matches = |ring: &[Option<MeasurementMsg>; RING]| ring[slot].filter(|m| m.k == est.k);
        if matches(&self.ring).is_none() {
            self.drain()?; // the measurement may have landed after the first drain
        }
        if self.lockstep && matches(&self.ring).is_none() {
            let since = Instant::now();
            while matches(&self.ring).is_none() && since.elapsed() < self.watchdog {
                std::thread::yield_now();
                self.drain()?;
            }
            if matches(&self.ring).is_none() {
                return Err(IpcError::Watchdog {
                    role: Role::Controller,
                    waiting_for: "the measurement that matches the observer's estimate",
                    timeout_ms: self.watchdog.as_millis() as u64,
                    after: est.k,
                });
            }
        }
        Ok(matches(&self.ring))
    }
}
