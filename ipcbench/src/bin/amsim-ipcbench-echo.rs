//! The echo side of one benchmark case as its own small program (`amsim-ipcbench-echo --spec
//! <json>`), doing what `amsim bench ipc-echo` does: answer the ping side, then print the
//! echo's report as one JSON line. The crate's tests start it as the echo process.

use std::io::Write;
use std::process::ExitCode;

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let [flag, spec] = args.as_slice() else {
        eprintln!("usage: amsim-ipcbench-echo --spec <json>");
        return ExitCode::from(2);
    };
    if flag != "--spec" {
        eprintln!("usage: amsim-ipcbench-echo --spec <json>");
        return ExitCode::from(2);
    }
    match amsim_ipcbench::echo::run(spec) {
        Ok(report) => {
            let mut out = std::io::stdout();
            match serde_json::to_string(&report) {
                Ok(json) => {
                    let _ = writeln!(out, "{json}");
                    let _ = out.flush();
                    ExitCode::SUCCESS
                }
                Err(e) => {
                    eprintln!("echo report: {e}");
                    ExitCode::FAILURE
                }
            }
        }
        Err(e) => {
            eprintln!("echo failed: {e}");
            ExitCode::FAILURE
        }
    }
}
