//! A run's shared memory is owner-only: during a live lockstep run (plant and observer
//! started by `amsim run`, the controller by the test as an external `amsim node`, so the
//! files of all three kinds of process exist), every file of this run's prefix in /dev/shm,
//! every file and directory under its iceoryx2 root, and its owner and info files have no
//! group or other permission bits. Only this run's own prefix is looked at; nothing is left.

mod common;

use common::ipc::{
    amsim_run_domain, assert_domain_clean, domain_name, finish, shm_files_of, wait_for_domain_file,
    wait_for_rows,
};
use std::os::unix::fs::PermissionsExt;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};

/// Every path under `dir` (directories included), `dir` itself first.
fn tree(dir: &Path, out: &mut Vec<PathBuf>) {
    out.push(dir.to_path_buf());
    for e in std::fs::read_dir(dir).into_iter().flatten().flatten() {
        let p = e.path();
        if p.is_dir() {
            tree(&p, out);
        } else {
            out.push(p);
        }
    }
}

#[test]
fn every_shared_memory_file_and_the_root_of_a_live_run_are_owner_only() {
    let name = domain_name("perm");
    let dir = common::temp_dir("perm", "live");
    let out = dir.join("out");
    let mut run = amsim_run_domain(
        &name,
        &out,
        &["--external", "controller", "--watchdog-ms", "10000"],
    );
    let dom = wait_for_domain_file(&out, &mut run);
    // The test process's own umask is left as it is (typically 022): the node must make its
    // files private itself.
    let mut node = Command::new(env!("CARGO_BIN_EXE_amsim"))
        .args(["node", "controller", "--spec"])
        .arg(dom["spec_file"].as_str().unwrap())
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    wait_for_rows(&out, &mut run, 200);

    let shm = shm_files_of(&name);
    let root = PathBuf::from(dom["root_path"].as_str().unwrap());
    let mut under_root = Vec::new();
    tree(&root, &mut under_root);
    let roots = std::env::temp_dir().join("amsim-iceoryx2");
    let claim = [
        roots.join(format!("amsim-{name}.owner")),
        roots.join(format!("amsim-{name}.json")),
    ];
    // Several nodes and services exist: the hub's services and three nodes' ports.
    assert!(
        shm.len() >= 10,
        "only {} files in /dev/shm: {shm:?}",
        shm.len()
    );
    assert!(under_root.len() >= 4, "{under_root:?}");
    let mut open = Vec::new();
    for p in shm.iter().chain(&under_root).chain(&claim) {
        let mode = std::fs::symlink_metadata(p)
            .unwrap_or_else(|e| panic!("{}: {e}", p.display()))
            .permissions()
            .mode();
        if mode & 0o077 != 0 {
            open.push(format!("{} {:o}", p.display(), mode & 0o7777));
        }
    }
    // Stop the run before asserting (a failed assert must not leave it behind).
    common::ipc::kill("-INT", run.id());
    let (o, text) = finish(run);
    let _ = node.kill();
    node.wait().unwrap();
    assert!(
        open.is_empty(),
        "readable or writable by group or others:\n{}",
        open.join("\n")
    );
    assert_eq!(o.status.code(), Some(130), "{text}");
    assert_domain_clean(&name);
}
