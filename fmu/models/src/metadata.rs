//! What both model descriptions share: the crate's version, authors, licence and copyright, the
//! default experiment and the units ([`info`]).

/// `copyright` of both model descriptions, from the crate's Cargo metadata (`authors`,
/// `license`).
pub const COPYRIGHT: &str = concat!(
    "Copyright (c) ",
    env!("CARGO_PKG_AUTHORS"),
    "; licensed under ",
    env!("CARGO_PKG_LICENSE")
);

/// The model information of one of amsim's FMUs, `model` being its `modelName` and
/// `modelIdentifier`: everything but the name, GUID and description is the same for all.
pub const fn info(
    model: &'static str,
    guid: &'static str,
    description: &'static str,
) -> amsim_fmi2::ModelInfo {
    amsim_fmi2::ModelInfo {
        model_name: model,
        model_identifier: model,
        guid,
        description,
        version: env!("CARGO_PKG_VERSION"),
        author: env!("CARGO_PKG_AUTHORS"),
        license: env!("CARGO_PKG_LICENSE"),
        copyright: COPYRIGHT,
        default_experiment: (0.0, 50.0, 0.001),
        units: crate::units::UNITS,
    }
}
