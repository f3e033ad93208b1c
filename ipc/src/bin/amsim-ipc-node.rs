//! A stand-alone node executable (`amsim-ipc-node node <role> --spec FILE`), the same loop as
//! `amsim node <role>`, so this crate's tests can run the orchestrator without the root binary.

use std::process::ExitCode;

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    if let [node, hub, flag, spec] = args.as_slice() {
        if node == "node"
            && hub == amsim_ipc::orchestrator::hub_process::HUB_ARG
            && flag == "--spec"
        {
            let spec = std::path::Path::new(spec);
            return ExitCode::from(amsim_ipc::orchestrator::hub_process::main_exit_code(spec));
        }
    }
    match amsim_ipc::node::parse_args(&args) {
        Ok((role, spec)) => ExitCode::from(amsim_ipc::node::main_exit_code(role, &spec)),
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::from(2)
        }
    }
}
