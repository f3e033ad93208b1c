//! `models!` and [`FmuModel`]: the one list of FMUs this repository builds is the crate root's
//! `models!` invocation, which declares each model's module and lists it in
//! [`crate::MODELS`]. The workspace takes every `fmu/export/<name>/` cdylib crate (a members
//! glob), `cargo xtask fmu` packages exactly the models listed, and the tests iterate over
//! them; a test checks that the list and the export folders agree. A new FMU is its model
//! folder `fmu/models/src/<name>/` (its `ScenarioModel`, variables, step, state, `intro.rs`
//! and `icon.png`), one entry in that list and its two-file export crate `fmu/export/<name>/`
//! (docs/architecture.md, "How to add an FMU model").

use amsim_fmi2::variable::{format_real, Access, Causality, VarType};
use amsim_fmi2::{description, documentation, Model};

/// One variable as a system file sees it: name, causality, type and, for a settable
/// variable, its start value as an XML literal.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Port {
    /// The variable name.
    pub name: &'static str,
    /// Its causality.
    pub causality: Causality,
    /// Its type.
    pub var_type: VarType,
    /// The start value of a settable variable (`1.8`, `true`, `cngftsm`), else `None`.
    pub start: Option<String>,
}

fn ports<M: Model>() -> Vec<Port> {
    M::variables()
        .iter()
        .map(|v| {
            let start = match &v.access {
                Access::Real {
                    set: Some(_),
                    start,
                    ..
                } => Some(format_real(*start)),
                Access::Integer {
                    set: Some(_),
                    start,
                    ..
                } => Some(start.to_string()),
                Access::Boolean {
                    set: Some(_),
                    start,
                    ..
                } => Some(start.to_string()),
                Access::String {
                    set: Some(_),
                    start,
                    ..
                } => Some((*start).to_string()),
                _ => None,
            };
            Port {
                name: v.name,
                causality: v.causality,
                var_type: v.var_type(),
                start,
            }
        })
        .collect()
}

/// One FMU: its model and the cdylib crate that exports it.
#[derive(Debug, Clone, Copy)]
pub struct FmuModel {
    /// `modelIdentifier`: the file stems of the `.fmu` and of its library.
    pub identifier: &'static str,
    /// The GUID.
    pub guid: &'static str,
    /// The cdylib package (`fmu/export/<folder>/Cargo.toml`), built as `lib<package>.so`.
    pub package: &'static str,
    /// The export folder under `fmu/export/`.
    pub folder: &'static str,
    /// `modelDescription.xml`.
    pub model_description: fn() -> String,
    /// The introduction of `documentation/index.html`.
    pub intro: &'static str,
    /// `model.png`, the icon at the archive's root (the model folder's `icon.png`, drawn by
    /// `fmu/models/icons/make_icons.py`).
    pub icon: &'static [u8],
    documentation: fn(&str) -> String,
    /// Every variable, in value-reference order (for the system files).
    pub ports: fn() -> Vec<Port>,
}

impl FmuModel {
    /// The entry of model `M`, exported by the crate in `fmu/export/<folder>` named `package`,
    /// documented with `intro` (HTML) before its generated variable table, with icon `icon`
    /// (PNG bytes).
    pub const fn of<M: Model>(
        folder: &'static str,
        package: &'static str,
        intro: &'static str,
        icon: &'static [u8],
    ) -> Self {
        Self {
            identifier: M::INFO.model_identifier,
            guid: M::INFO.guid,
            package,
            folder,
            model_description: description::model_description::<M>,
            intro,
            icon,
            documentation: documentation::documentation::<M>,
            ports: ports::<M>,
        }
    }

    /// `documentation/index.html`.
    pub fn documentation(&self) -> String {
        (self.documentation)(self.intro)
    }

    /// The library cargo builds for [`FmuModel::package`].
    pub fn library_file(&self) -> String {
        format!("lib{}.so", self.package.replace('-', "_"))
    }
}

/// Declare the FMU models: `models!(folder::Type, …)` declares each model's module
/// `fmu/models/src/<folder>/` and lists it in `MODELS` with its exported instance type
/// `<folder>::<Type>`, documentation introduction `<folder>::intro::INTRO`, icon
/// `<folder>/icon.png` and cdylib crate `fmu/export/<folder>/` named `amsim-fmu-<folder>`.
/// Invoked once, in the crate root: its list is the one list of FMU models.
macro_rules! models {
    ($($folder:ident :: $fmu:ident),+ $(,)?) => {
        $(pub mod $folder;)+

        /// Every FMU of the repository.
        pub const MODELS: &[$crate::registry::FmuModel] = &[$(
            $crate::registry::FmuModel::of::<$folder::$fmu>(
                stringify!($folder),
                concat!("amsim-fmu-", stringify!($folder)),
                $folder::intro::INTRO,
                include_bytes!(concat!(stringify!($folder), "/icon.png")),
            ),
        )+];
    };
}
