//! The controller FMU's variable table: value reference = position in [`VARIABLES`]. Inputs and
//! outputs carry the CSV column names of MODEL.md §9; parameters carry the scenario-file keys.
//! The control laws' gains come from the laws' own parameter tables
//! ([`amsim_controller::Scenario::gain_params`]), between the other parameters and the inputs;
//! they, the `reference.*` set-points and `options.force_kp/ki` are tunable, the rest fixed.

use super::model::{ControllerFmu, F_MEAS, MEAS, REAL_INPUTS, REAL_OUTPUTS, REFS};
use super::step;
use amsim_controller::law::param::{ParamValue, ScenarioParam};
use amsim_controller::law::GAIN_PARAM_COUNT;
use amsim_controller::{ControllerKind, Scenario};
use amsim_fmi2::{param, store, Access, Causality, Dependencies, Variability, Variable};
use std::sync::LazyLock;

type V = Variable<ControllerFmu>;

macro_rules! meas {
    ($i:expr, $name:literal, $unit:literal, $descr:literal) => {
        V {
            name: $name,
            description: $descr,
            causality: Causality::Input,
            variability: Variability::Continuous,
            access: Access::Real {
                unit: Some($unit),
                start: 0.0,
                get: |m, _| Ok(m.inputs().real[MEAS + $i]),
                set: Some(|m, _, v| {
                    let i = m.inputs_mut();
                    i.real[MEAS + $i] = v;
                    i.inputs_changed = true;
                }),
            },
            dependencies: Dependencies::None,
        }
    };
}

macro_rules! reference {
    ($i:expr, $name:literal, $unit:literal, $descr:literal) => {
        V {
            name: $name,
            description: $descr,
            causality: Causality::Input,
            variability: Variability::Discrete,
            access: Access::Real {
                unit: Some($unit),
                start: 0.0,
                get: |m, _| Ok(m.inputs().real[REFS + $i]),
                set: Some(|m, _, v| {
                    let i = m.inputs_mut();
                    i.real[REFS + $i] = v;
                    i.inputs_changed = true;
                }),
            },
            dependencies: Dependencies::None,
        }
    };
}

macro_rules! out {
    ($name:literal, $unit:expr, $descr:literal, |$o:ident| $e:expr) => {
        V {
            name: $name,
            description: $descr,
            causality: Causality::Output,
            variability: Variability::Discrete,
            access: Access::Real {
                unit: $unit,
                start: 0.0,
                get: |m, _| step::output(m).map(|$o| $e),
                set: None,
            },
            dependencies: Dependencies::AllInputs,
        }
    };
}

/// The parameters before the gains, as an array expression (value references from 0).
macro_rules! head {
    () => { [
    param!(Real "simulation.h", Some("s"), 0.001,
        "Sample period h of the controller: it samples at t_k = k h whatever the communication step"),
    param!(String "controller", ControllerKind::PAPER.name(), &ControllerKind::NAMES,
        concat!("Control law: ", amsim_controller::law_text!(names, ", "),
            " (default ", amsim_controller::law_text!(paper_name), ", the paper's)")),
    param!(Boolean "external_references", false,
        "false: the paper references of the reference.* parameters; true: the inputs x_d, y_d, z_d, psi_d, F_d_ref, dF_d_ref, force_mode"),
    param!(Real "plant.m", Some("kg"), 1.8, "Controller model: mass m"),
    param!(Real "plant.g", Some("m/s2"), 9.8, "Controller model: gravity g"),
    param!(Real "plant.ix", Some("kg.m2"), 0.1535, "Controller model: inertia Ix"),
    param!(Real "plant.iy", Some("kg.m2"), 0.1535, "Controller model: inertia Iy"),
    param!(Real "plant.iz", Some("kg.m2"), 0.307, "Controller model: inertia Iz"),
    param!(Real "plant.kt", Some("kg/s"), 0.09, "Controller model: drag coefficient kt"),
    param!(Real "plant.l", Some("m"), 0.25, "Controller model: centre to motor shaft l"),
    param!(tunable Real "reference.x_d", Some("m"), 0.0, "Internal reference x_d (position mode)"),
    param!(tunable Real "reference.y_d", Some("m"), 1.0, "Internal reference y_d"),
    param!(tunable Real "reference.z_d", Some("m"), 1.0, "Internal reference z_d"),
    param!(tunable Real "reference.psi_d", Some("rad"), 0.0, "Internal reference psi_d"),
    param!(tunable Real "reference.force_start", Some("s"), 10.0,
        "Internal references: start of force mode on x"),
    param!(tunable Real "reference.force_rate", Some("N/s"), 0.5, "Internal references: slope of the F_d ramp"),
    param!(tunable Real "reference.force_max", Some("N"), 5.0, "Internal references: final F_d"),
    param!(Real "observer.eta1", Some("1/s"), -20.0, "Position ESO gain eta1 (< 0, Table 4)"),
    param!(Real "observer.eta2", Some("1/s2"), -400.0, "Position ESO gain eta2 (< 0)"),
    param!(Real "observer.eta3", Some("1/s"), -60.0, "Attitude ESO gain eta3 (< 0)"),
    param!(Real "observer.eta4", Some("1/s2"), -900.0, "Attitude ESO gain eta4 (< 0)"),
    param!(String "options.switching", "sat", &["sat", "sign"],
        "[option] reaching-law switching: sat(s/eps) (default) or the printed sgn"),
    param!(String "options.surface_derivative", "exact", &["exact", "printed-sgn"],
        "[option] last bracket term: exact derivative (default) or with the printed extra sgn(e)"),
    param!(String "options.angle_inversion", "asin", &["asin", "atan", "atan-piecewise", "thrust-vector"],
        "[option] desired-angle inversion: asin (default), atan, atan-piecewise (eq. 23 as printed), thrust-vector"),
    param!(String "options.desired_rate", "zero", &["zero", "filtered"],
        "[option] desired-angle rate: zero (default) or filtered (dirty derivative, analytic in force mode)"),
    param!(Real "options.rate_filter_tau", Some("s"), 0.01,
        "[option] time constant of the desired-angle dirty derivative"),
    param!(String "options.u4_scaling", "restored", &["restored", "printed"],
        "[option] U4 = -(L+v) Iz / l (restored, default) or -(L+v) Iz (printed)"),
    param!(String "options.force_feedback", "estimate", &["estimate", "measured"],
        "Force law: estimate (the paper, theta_d = atan(F_d/(m g))) or measured (PI correction on F_d - F_meas)"),
    param!(tunable Real "options.force_kp", None, 0.0, "Measured-force correction: proportional gain"),
    param!(tunable Real "options.force_ki", Some("1/s"), 1.0, "Measured-force correction: integral gain"),
    param!(String "options.eso_input", "realized", &["realized", "commanded"],
        "[option] position-ESO input: realized from U1 and attitude (default) or the commanded u_i"),
    ] };
}

/// The inputs and outputs after the gains, as an array expression.
macro_rules! tail {
    () => { [
    // Inputs: the measured state (wire from amsim_plant by name) and external references.
    meas!(0, "x", "m", "Measured position x"),
    meas!(1, "y", "m", "Measured position y"),
    meas!(2, "z", "m", "Measured position z (up)"),
    meas!(3, "phi", "rad", "Measured roll"),
    meas!(4, "theta", "rad", "Measured pitch"),
    meas!(5, "psi", "rad", "Measured yaw"),
    meas!(6, "vx", "m/s", "Measured velocity x"),
    meas!(7, "vy", "m/s", "Measured velocity y"),
    meas!(8, "vz", "m/s", "Measured velocity z"),
    meas!(9, "p", "rad/s", "Measured roll rate dphi/dt"),
    meas!(10, "q", "rad/s", "Measured pitch rate dtheta/dt"),
    meas!(11, "r", "rad/s", "Measured yaw rate dpsi/dt"),
    V {
        name: "F_meas",
        description:
            "The board sensor's contact-force reading (used if options.force_feedback = measured)",
        causality: Causality::Input,
        variability: Variability::Continuous,
        access: Access::Real {
            unit: Some("N"),
            start: 0.0,
            get: |m, _| Ok(m.inputs().real[F_MEAS]),
            set: Some(|m, _, v| {
                let i = m.inputs_mut();
                i.real[F_MEAS] = v;
                i.inputs_changed = true;
            }),
        },
        dependencies: Dependencies::None,
    },
    reference!(0, "x_d", "m", "Reference x_d (used if external_references)"),
    reference!(1, "y_d", "m", "Reference y_d (used if external_references)"),
    reference!(2, "z_d", "m", "Reference z_d (used if external_references)"),
    reference!(
        3,
        "psi_d",
        "rad",
        "Reference psi_d (used if external_references)"
    ),
    reference!(
        4,
        "F_d_ref",
        "N",
        "Desired contact force F_d (used if external_references)"
    ),
    reference!(
        5,
        "dF_d_ref",
        "N/s",
        "dF_d/dt, for options.desired_rate = filtered (used if external_references)"
    ),
    V {
        name: "force_mode",
        description: "x channel in force mode (used if external_references)",
        causality: Causality::Input,
        variability: Variability::Discrete,
        access: Access::Boolean {
            start: false,
            get: |m, _| Ok(m.inputs().force_mode),
            set: Some(|m, _, v| {
                let i = m.inputs_mut();
                i.force_mode = v;
                i.inputs_changed = true;
            }),
        },
        dependencies: Dependencies::None,
    },
    // Outputs: the command (direct feedthrough) and diagnostics.
    out!("U1", Some("N"), "Total thrust U1", |o| o.command.u[0]),
    out!("U2", Some("N.m"), "Roll torque U2", |o| o.command.u[1]),
    out!("U3", Some("N.m"), "Pitch torque U3", |o| o.command.u[2]),
    out!("U4", Some("N.m"), "Yaw torque U4", |o| o.command.u[3]),
    out!("ux_cmd", Some("m/s2"), "Commanded virtual input u_x", |o| o
        .command
        .virt[0]),
    out!("uy_cmd", Some("m/s2"), "Commanded virtual input u_y", |o| o
        .command
        .virt[1]),
    out!("uz_cmd", Some("m/s2"), "Commanded virtual input u_z", |o| o
        .command
        .virt[2]),
    out!("phi_d", Some("rad"), "Desired roll", |o| o
        .diagnostics
        .phi_d),
    out!("theta_d", Some("rad"), "Desired pitch", |o| o
        .diagnostics
        .theta_d),
    out!(
        "F_d",
        Some("N"),
        "Desired contact force used at this sample",
        |o| o.reference.force
    ),
    out!("Dhat_x_m", Some("m/s2"), "ESO estimate D_x/m", |o| o
        .estimates
        .d_m[0]),
    out!("Dhat_y_m", Some("m/s2"), "ESO estimate D_y/m", |o| o
        .estimates
        .d_m[1]),
    out!("Dhat_z_m", Some("m/s2"), "ESO estimate D_z/m", |o| o
        .estimates
        .d_m[2]),
    out!(
        "Lhat_phi",
        Some("rad/s2"),
        "ESO estimate of the lumped roll disturbance",
        |o| o.estimates.l[0]
    ),
    out!(
        "Lhat_theta",
        Some("rad/s2"),
        "ESO estimate of the lumped pitch disturbance",
        |o| o.estimates.l[1]
    ),
    out!(
        "Lhat_psi",
        Some("rad/s2"),
        "ESO estimate of the lumped yaw disturbance",
        |o| o.estimates.l[2]
    ),
    out!(
        "s_x",
        Some("m/s"),
        "Sliding variable of x (0 in force mode; 0 or a law's analogue without a surface, MODEL.md §6)",
        |o| o.diagnostics.s[0]
    ),
    out!("s_y", Some("m/s"), "Sliding variable of y", |o| o
        .diagnostics
        .s[1]),
    out!("s_z", Some("m/s"), "Sliding variable of z", |o| o
        .diagnostics
        .s[2]),
    out!("s_phi", Some("rad/s"), "Sliding variable of roll", |o| o
        .diagnostics
        .s[3]),
    out!("s_theta", Some("rad/s"), "Sliding variable of pitch", |o| o
        .diagnostics
        .s[4]),
    out!("s_psi", Some("rad/s"), "Sliding variable of yaw", |o| o
        .diagnostics
        .s[5]),
    V {
        name: "force_mode_active",
        description: "Whether the x channel was in force mode at this sample",
        causality: Causality::Output,
        variability: Variability::Discrete,
        access: Access::Boolean {
            start: false,
            get: |m, _| step::output(m).map(|o| o.reference.force_mode),
            set: None,
        },
        dependencies: Dependencies::AllInputs,
    },
    V {
        name: "tilt_guard_hits",
        description: "Samples so far whose cos(phi) cos(theta) hit the 1e-3 guard",
        causality: Causality::Output,
        variability: Variability::Discrete,
        access: Access::Integer {
            start: 0,
            get: |m, _| step::tilt_guard_hits(m),
            set: None,
        },
        dependencies: Dependencies::AllInputs,
    },
    // Parameters of the third interface, after everything (the earlier value references stay).
    param!(Integer "fmu.max_samples_per_step", crate::params::MAX_SAMPLES_DEFAULT,
        "Most samples one fmi2DoStep may run (>= 1); a longer step returns fmi2Error"),
    ] };
}

/// Every variable of `amsim_controller`: the parameters of `head!`, every law's gains (start
/// values the paper scenario's), then the inputs and outputs of `tail!`.
///
/// Built on first use into a fixed array, without heap memory: an importer may load and unload
/// the library once per instance, and a heap block owned by a static would leak on every unload.
pub static VARIABLES: LazyLock<[V; LEN]> = LazyLock::new(|| {
    let gains = Scenario::paper().gain_params();
    let mut all = head!()
        .into_iter()
        .chain(gains.into_iter().map(gain))
        .chain(tail!());
    let table = std::array::from_fn(|_| all.next().expect("LEN counts every variable"));
    debug_assert!(all.next().is_none(), "LEN counts every variable");
    table
});

/// A law's gain as a tunable parameter kept in the parameter store (as `param!` declares
/// one): settable between steps, it takes effect at the controller's next sample.
fn gain(p: ScenarioParam) -> V {
    V {
        name: p.key,
        description: p.description,
        causality: Causality::Parameter,
        variability: Variability::Tunable,
        access: match p.value {
            ParamValue::Real(start) => Access::Real {
                unit: p.unit,
                start,
                get: store::get_real,
                set: Some(store::set_real),
            },
            ParamValue::Integer(start) => Access::Integer {
                start: i32::try_from(start).unwrap_or(i32::MAX),
                get: store::get_integer,
                set: Some(store::set_integer),
            },
        },
        dependencies: Dependencies::None,
    }
}

const HEAD_LEN: usize = (&head!() as &[V]).len();
const TAIL_LEN: usize = (&tail!() as &[V]).len();
/// How many variables there are.
const LEN: usize = HEAD_LEN + GAIN_PARAM_COUNT + TAIL_LEN;

/// Parameters that are not scenario keys.
pub const NON_SCENARIO: &[&str] = &[
    "controller",
    "external_references",
    crate::params::MAX_SAMPLES,
];

/// The settable variables that the second interface (GUID [`super::guid::GUID_V2`]) did not have.
pub const NEW_IN_V3: &[&str] = &[crate::params::MAX_SAMPLES];

/// The value reference of the input or output called `name` (evaluated at compile time; a
/// name that is not in the table fails the build).
const fn vr_of(name: &str) -> u32 {
    let tail: &[V] = &tail!();
    let mut i = 0;
    while i < tail.len() {
        if eq(tail[i].name.as_bytes(), name.as_bytes()) {
            return (HEAD_LEN + GAIN_PARAM_COUNT + i) as u32;
        }
        i += 1;
    }
    panic!("no such variable")
}

const fn eq(a: &[u8], b: &[u8]) -> bool {
    if a.len() != b.len() {
        return false;
    }
    let mut i = 0;
    while i < a.len() {
        if a[i] != b[i] {
            return false;
        }
        i += 1;
    }
    true
}

/// Every Real input (`x … r`, `F_meas`, `x_d … dF_d_ref`, contiguous value references) as one
/// block of direct slots (`Model::REAL_INPUT_BLOCK`): the master's per-sample `fmi2SetReal`.
pub const REAL_INPUT_BLOCK: (u32, u32) = (vr_of("x"), REAL_INPUTS as u32);

/// Every Real output (`U1 … s_psi`, contiguous value references) as one block
/// (`Model::REAL_OUTPUT_BLOCK`): the master's per-sample `fmi2GetReal`.
pub const REAL_OUTPUT_BLOCK: (u32, u32) = (vr_of("U1"), REAL_OUTPUTS as u32);

#[cfg(test)]
mod tests {
    use super::*;
    use amsim_fmi2::Access;

    #[test]
    fn the_direct_blocks_are_every_real_input_and_output() {
        let (first, n) = REAL_INPUT_BLOCK;
        let mut names: Vec<&str> = amsim_plant::STATE_NAMES.to_vec();
        names.extend([
            "F_meas", "x_d", "y_d", "z_d", "psi_d", "F_d_ref", "dF_d_ref",
        ]);
        assert_eq!(n as usize, names.len());
        for (i, name) in names.iter().enumerate() {
            let v = &VARIABLES[first as usize + i];
            assert_eq!(v.name, *name);
            assert_eq!(v.causality, Causality::Input);
            assert!(matches!(v.access, Access::Real { set: Some(_), .. }));
        }
        assert_eq!(&names[MEAS..MEAS + 12], &amsim_plant::STATE_NAMES[..]);
        assert_eq!(names[F_MEAS], "F_meas");
        assert_eq!(names[REFS], "x_d");
        let (first, n) = REAL_OUTPUT_BLOCK;
        let outputs = [
            "U1",
            "U2",
            "U3",
            "U4",
            "ux_cmd",
            "uy_cmd",
            "uz_cmd",
            "phi_d",
            "theta_d",
            "F_d",
            "Dhat_x_m",
            "Dhat_y_m",
            "Dhat_z_m",
            "Lhat_phi",
            "Lhat_theta",
            "Lhat_psi",
            "s_x",
            "s_y",
            "s_z",
            "s_phi",
            "s_theta",
            "s_psi",
        ];
        assert_eq!(n as usize, outputs.len());
        for (i, name) in outputs.iter().enumerate() {
            let v = &VARIABLES[first as usize + i];
            assert_eq!(v.name, *name);
            assert_eq!(v.causality, Causality::Output);
            assert!(matches!(v.access, Access::Real { set: None, .. }));
        }
        // The Real outputs after the block are not Reals (the block is all of them).
        let after = &VARIABLES[first as usize + outputs.len()];
        assert!(
            !matches!(after.access, Access::Real { .. }),
            "{}",
            after.name
        );
    }
}
