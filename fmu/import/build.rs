//! Compiles the C shim of the FMI logger (`csrc/logger.c`): the FMI 2.0 logger is a C-variadic
//! function, which stable Rust cannot define.

fn main() {
    println!("cargo:rerun-if-changed=csrc/logger.c");
    cc::Build::new()
        .file("csrc/logger.c")
        .warnings(true)
        .compile("amsim_fmu_import_logger");
}
