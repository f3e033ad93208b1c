//! The plant side of the loop, amsim's plant or a plant FMU, behind the two calls the loop
//! makes of it (MODEL.md §7 steps 1 and 4): [`PlantSide::measure`] and [`PlantSide::advance`].
//! The in-process FMU master and the plant node both drive it.

use crate::error::Stop;
use crate::side::{FmuPlant, PlantReading, PreparedFmu};
use amsim_controller::closed_loop::PlantStack;
use amsim_controller::signals::{Command, Measurement};
use amsim_controller::{Divergence, Scenario};
use amsim_fmu_import::ImportError;
use amsim_plant::PlantParams;

/// amsim's plant or a plant FMU.
#[derive(Debug)]
pub enum PlantSide {
    /// amsim's plant.
    Native(Box<PlantStack>),
    /// A plant FMU.
    Fmu(Box<FmuPlant>),
}

impl PlantSide {
    /// The plant FMU `fmu` if given (instantiated and initialised), else amsim's plant of `sc`.
    pub fn new(sc: &Scenario, fmu: Option<&PreparedFmu>) -> Result<Self, ImportError> {
        Ok(match fmu {
            Some(p) => Self::Fmu(Box::new(FmuPlant::new(p)?)),
            None => Self::Native(Box::new(PlantStack::from_scenario(sc))),
        })
    }

    /// Step 1 at sample `k` (time `t`): what the controller sees and what is logged.
    pub fn measure(&mut self, k: u64, t: f64) -> Result<PlantReading, ImportError> {
        match self {
            Self::Native(p) => Ok(PlantReading {
                meas: p.measure(k),
                truth: p.truth(k),
                force_f: None,
            }),
            Self::Fmu(p) => p.read(t),
        }
    }

    /// What the controller sees at sample `k` (time `t`) alone (amsim's plant: without the
    /// logged truth).
    pub fn measurement(&mut self, k: u64, t: f64) -> Result<Measurement, ImportError> {
        match self {
            Self::Native(p) => Ok(p.measure(k)),
            Self::Fmu(p) => Ok(p.read(t)?.meas),
        }
    }

    /// After the last sample (no step follows): a divergence if its command is non-finite.
    pub fn check_last(&self, k: u64, t: f64, cmd: &Command) -> Result<(), Divergence> {
        match self {
            Self::Native(p) => p.check_command(k, cmd),
            Self::Fmu(_) => check_command(k, t, cmd),
        }
    }

    /// Step 4 at sample `k` (time `t`): apply `cmd` over `[t, t + h]`. A non-finite command
    /// is a divergence (named by its input), as in the in-process loop.
    pub fn advance(&mut self, k: u64, t: f64, h: f64, cmd: &Command) -> Result<(), Stop> {
        match self {
            Self::Native(p) => Ok(p.advance(k, cmd)?),
            Self::Fmu(p) => {
                check_command(k, t, cmd)?;
                Ok(p.advance(t, h, cmd)?)
            }
        }
    }

    /// The parameters the log's derived columns use: the scenario's true plant (an FMU's own
    /// are not known to amsim).
    pub fn params(&self, sc: &Scenario) -> PlantParams {
        match self {
            Self::Native(p) => *p.plant().params(),
            Self::Fmu(_) => sc.true_plant(),
        }
    }
}

/// A divergence if `cmd` has a non-finite input (named `U1 … U4`).
pub fn check_command(k: u64, t: f64, cmd: &Command) -> Result<(), Divergence> {
    const INPUTS: [&str; 4] = ["U1", "U2", "U3", "U4"];
    match cmd.u.iter().position(|v| !v.is_finite()) {
        Some(i) => Err(Divergence {
            t,
            k,
            channel: INPUTS[i],
        }),
        None => Ok(()),
    }
}
