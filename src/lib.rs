//! The `amsim` command-line application's library part: output writers (CSV, metrics JSON),
//! the comparison table, plots, and the commands the binary dispatches to.

#![warn(missing_docs)]

pub mod atomic;
pub mod bench_cli;
pub mod csv;
pub mod csv_stream;
pub mod fmu_cli;
pub mod fmu_loop;
pub mod ipc_cli;
/// The FMU side of the loop (crate amsim-fmu-cosim, shared with the `amsim run` nodes).
pub use amsim_fmu_cosim::side as fmu_side;
/// What an imported FMU is wired to (crate amsim-fmu-cosim).
pub use amsim_fmu_cosim::signals as fmu_signals;
pub mod law_arg;
pub mod plot_decimate;
pub mod plots;
pub mod plots_bench;
pub mod png_file;
pub mod progress;
pub mod scenario_source;
pub mod study;
pub mod sweep;
pub mod table;
pub mod watch;
