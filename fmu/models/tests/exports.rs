//! Both shared libraries export all 34 `fmi2*` functions (one missing symbol makes fmpy fail to
//! load and libcosim crash), and report the FMI version and platform.

mod support;

use amsim_fmi2::export::FUNCTIONS;
use fmi::traits::FmiImport;
use std::ffi::{c_char, CStr};

#[test]
fn every_fmi2_function_is_exported_by_both_libraries() {
    for name in ["amsim_controller", "amsim_plant"] {
        let fmu = support::Fmu::load(name);
        let path = fmu
            .import
            .archive_path()
            .join(fmu.import.shared_lib_path(name).expect("library path"));
        // SAFETY: loading our own FMU library, which has no initialisers with preconditions.
        let lib = unsafe { libloading::Library::new(&path) }.expect("dlopen");
        for f in FUNCTIONS {
            // SAFETY: only the symbol's presence is checked here.
            let sym = unsafe { lib.get::<*const ()>(f.as_bytes()) };
            assert!(sym.is_ok(), "{name}: {f} is not exported");
        }
        // SAFETY: both take no arguments and return a static C string.
        unsafe {
            let version = lib
                .get::<unsafe extern "C" fn() -> *const c_char>(b"fmi2GetVersion")
                .unwrap();
            assert_eq!(CStr::from_ptr(version()).to_str().unwrap(), "2.0");
            let platform = lib
                .get::<unsafe extern "C" fn() -> *const c_char>(b"fmi2GetTypesPlatform")
                .unwrap();
            assert_eq!(CStr::from_ptr(platform()).to_str().unwrap(), "default");
        }
    }
}
