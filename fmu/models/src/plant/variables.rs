//! The plant FMU's variable table: value reference = position in [`VARIABLES`]. Inputs and
//! outputs carry the CSV column names of MODEL.md §9; parameters carry the scenario-file keys
//! (the `disturbance.*` ones describe the profile, see `configuration`). The realism
//! parameters (`sensors.*`, `actuators.*`, `mismatch.*`, MODEL.md §12) come
//! last, so the value references of the earlier interface are unchanged.
//!
//! The state outputs `x … r` are what the plant's sensors report at t_k: the true state with
//! `[sensors]` off (the default), the noisy measurement otherwise — the controller's input.

use super::model::PlantFmu;
use super::outputs;
use amsim_fmi2::{param, Access, Causality, Dependencies, Variability, Variable};

type V = Variable<PlantFmu>;

macro_rules! init {
    ($name:literal, $unit:literal, $descr:literal) => {
        param!(Real $name, Some($unit), 0.0, $descr)
    };
}

macro_rules! input {
    ($i:expr, $name:literal, $unit:literal, $descr:literal) => {
        V {
            name: $name,
            description: $descr,
            causality: Causality::Input,
            variability: Variability::Continuous,
            access: Access::Real {
                unit: Some($unit),
                start: 0.0,
                get: |m, _| Ok(m.inputs().u[$i]),
                set: Some(|m, _, v| m.inputs_mut().u[$i] = v),
            },
            dependencies: Dependencies::None,
        }
    };
}

macro_rules! out {
    ($name:literal, $unit:literal, $deps:expr, $descr:literal, |$m:ident| $e:expr) => {
        V {
            name: $name,
            description: $descr,
            causality: Causality::Output,
            variability: Variability::Continuous,
            access: Access::Real {
                unit: Some($unit),
                start: 0.0,
                get: |$m, _| $e,
                set: None,
            },
            dependencies: $deps,
        }
    };
}

macro_rules! state_out {
    ($i:expr, $name:literal, $unit:literal, $descr:literal) => {
        out!($name, $unit, Dependencies::None, $descr, |m| {
            outputs::measured(m).map(|s| s[$i])
        })
    };
}

/// Every variable of `amsim_plant`.
pub static VARIABLES: &[V] = &[
    param!(Real "simulation.h", Some("s"), 0.001,
        "Integration period h: each communication step is a whole number of RK4 periods"),
    param!(Integer "simulation.substeps", 1, "RK4 substeps per period h"),
    param!(Real "plant.m", Some("kg"), 1.8, "Mass m (Table 1)"),
    param!(Real "plant.g", Some("m/s2"), 9.8, "Gravity g"),
    param!(Real "plant.ix", Some("kg.m2"), 0.1535, "Inertia Ix"),
    param!(Real "plant.iy", Some("kg.m2"), 0.1535, "Inertia Iy"),
    param!(Real "plant.iz", Some("kg.m2"), 0.307, "Inertia Iz"),
    param!(Real "plant.kt", Some("kg/s"), 0.09, "Translational drag coefficient kt"),
    param!(Real "plant.l", Some("m"), 0.25, "Centre to motor shaft l"),
    init!("initial.x", "m", "Initial x"),
    init!("initial.y", "m", "Initial y"),
    init!("initial.z", "m", "Initial z"),
    init!("initial.phi", "rad", "Initial roll"),
    init!("initial.theta", "rad", "Initial pitch"),
    init!("initial.psi", "rad", "Initial yaw"),
    init!("initial.vx", "m/s", "Initial vx"),
    init!("initial.vy", "m/s", "Initial vy"),
    init!("initial.vz", "m/s", "Initial vz"),
    init!("initial.p", "rad/s", "Initial roll rate"),
    init!("initial.q", "rad/s", "Initial pitch rate"),
    init!("initial.r", "rad/s", "Initial yaw rate"),
    param!(String "disturbance.profile", "paper", &["paper", "none", "custom"],
        "Disturbance: paper (eq. 29 with the disturbance.position.* / disturbance.attitude.* terms), none, or custom (disturbance.custom)"),
    param!(String "disturbance.custom", "",
        &[],
        "For profile custom: the body of a scenario [disturbance] table, e.g. y = [{ kind = \"constant\", value = 2.0 }]"),
    param!(Real "disturbance.position.base", Some("m/s2"), 6.0, "Paper profile, x/y/z D/m: constant part"),
    param!(Real "disturbance.position.amplitude", Some("m/s2"), 2.0, "Paper profile, x/y/z: amplitude"),
    param!(Real "disturbance.position.omega", Some("rad/s"), 1.0, "Paper profile, x/y/z: angular frequency"),
    param!(Real "disturbance.position.t1", Some("s"), 10.0, "Paper profile, x/y/z: end of the constant branch"),
    param!(Real "disturbance.position.t2", Some("s"), 20.0, "Paper profile, x/y/z: end of the cosine branch"),
    param!(Real "disturbance.attitude.base", Some("rad/s2"), 0.5, "Paper profile, roll/pitch/yaw: constant part"),
    param!(Real "disturbance.attitude.amplitude", Some("rad/s2"), 0.3, "Paper profile, roll/pitch/yaw: amplitude"),
    param!(Real "disturbance.attitude.omega", Some("rad/s"), 0.5, "Paper profile, roll/pitch/yaw: angular frequency"),
    param!(Real "disturbance.attitude.t1", Some("s"), 10.0, "Paper profile, roll/pitch/yaw: end of the constant branch"),
    param!(Real "disturbance.attitude.t2", Some("s"), 20.0, "Paper profile, roll/pitch/yaw: end of the cosine branch"),
    input!(0, "U1", "N", "Total thrust U1, held over the step"),
    input!(1, "U2", "N.m", "Roll torque U2"),
    input!(2, "U3", "N.m", "Pitch torque U3"),
    input!(3, "U4", "N.m", "Yaw torque U4"),
    state_out!(0, "x", "m", "Position x"),
    state_out!(1, "y", "m", "Position y"),
    state_out!(2, "z", "m", "Position z (up)"),
    state_out!(3, "phi", "rad", "Roll"),
    state_out!(4, "theta", "rad", "Pitch"),
    state_out!(5, "psi", "rad", "Yaw"),
    state_out!(6, "vx", "m/s", "Velocity x"),
    state_out!(7, "vy", "m/s", "Velocity y"),
    state_out!(8, "vz", "m/s", "Velocity z"),
    state_out!(9, "p", "rad/s", "Roll rate dphi/dt"),
    state_out!(10, "q", "rad/s", "Pitch rate dtheta/dt"),
    state_out!(11, "r", "rad/s", "Yaw rate dpsi/dt"),
    out!(
        "F",
        "N",
        Dependencies::None,
        "Contact force as the paper reports it, m g tan(theta)",
        |m| outputs::contact_force(m)
    ),
    out!(
        "Fx_thrust",
        "N",
        Dependencies::Inputs(&["U1"]),
        "Horizontal thrust U1 (cphi stheta cpsi + sphi spsi) with the current input U1",
        |m| outputs::thrust_x_now(m)
    ),
    out!(
        "Dx_m",
        "m/s2",
        Dependencies::None,
        "True disturbance D_x/m",
        |m| outputs::truth(m).map(|t| t.d_m[0])
    ),
    out!(
        "Dy_m",
        "m/s2",
        Dependencies::None,
        "True disturbance D_y/m",
        |m| outputs::truth(m).map(|t| t.d_m[1])
    ),
    out!(
        "Dz_m",
        "m/s2",
        Dependencies::None,
        "True disturbance D_z/m",
        |m| outputs::truth(m).map(|t| t.d_m[2])
    ),
    out!(
        "L_phi",
        "rad/s2",
        Dependencies::None,
        "True lumped roll disturbance (gyroscopic + external)",
        |m| outputs::truth(m).map(|t| t.l[0])
    ),
    out!(
        "L_theta",
        "rad/s2",
        Dependencies::None,
        "True lumped pitch disturbance",
        |m| outputs::truth(m).map(|t| t.l[1])
    ),
    out!(
        "L_psi",
        "rad/s2",
        Dependencies::None,
        "True lumped yaw disturbance",
        |m| outputs::truth(m).map(|t| t.l[2])
    ),
    out!(
        "D_phi",
        "rad/s2",
        Dependencies::None,
        "External roll disturbance alone",
        |m| outputs::external_attitude(m, 0)
    ),
    out!(
        "D_theta",
        "rad/s2",
        Dependencies::None,
        "External pitch disturbance alone",
        |m| outputs::external_attitude(m, 1)
    ),
    out!(
        "D_psi",
        "rad/s2",
        Dependencies::None,
        "External yaw disturbance alone",
        |m| outputs::external_attitude(m, 2)
    ),
    param!(Boolean "contact.enabled", false, "Contact surface (the board) present"),
    param!(Real "contact.point.x", Some("m"), 0.0, "A point of the contact plane: x"),
    param!(Real "contact.point.y", Some("m"), 0.0, "A point of the contact plane: y"),
    param!(Real "contact.point.z", Some("m"), 0.0, "A point of the contact plane: z"),
    param!(Real "contact.normal.x", None, -1.0, "Plane normal (wall towards vehicle, normalised; not zero): x"),
    param!(Real "contact.normal.y", None, 0.0, "Plane normal: y"),
    param!(Real "contact.normal.z", None, 0.0, "Plane normal: z"),
    param!(Real "contact.arm_length", Some("m"), 0.2, "Effective arm length L beyond the body (tool tip = p + L b1)"),
    param!(String "contact.model", "kelvin_voigt", &["kelvin_voigt", "hunt_crossley"],
        "Normal-force law: kelvin_voigt max(0, k d + c d') or hunt_crossley max(0, k d^e (1 + lambda d'))"),
    param!(Real "contact.stiffness", None, 2000.0, "Contact stiffness k (N/m, or N/m^e for hunt_crossley)"),
    param!(Real "contact.damping", None, 60.0, "Contact damping c (N.s/m, or lambda in s/m for hunt_crossley)"),
    param!(Real "contact.exponent", None, 1.5, "Hunt-Crossley exponent e"),
    param!(Real "contact.friction", None, 0.3, "Coulomb friction coefficient mu"),
    param!(Real "contact.friction_velocity", Some("m/s"), 0.01, "Friction regularisation speed v_s"),
    param!(Boolean "contact.moment", true, "The contact force's moment about the centre of mass acts on the attitude"),
    param!(Real "contact.sensor.rate", Some("1/s"), 200.0, "Force sensor sample rate, Sa/s (held between samples; 0: every period h)"),
    param!(Real "contact.sensor.noise", Some("N"), 0.0, "Force sensor Gaussian noise sigma"),
    param!(Integer "contact.sensor.seed", 0, "Force sensor noise seed"),
    param!(Integer "sensors.seed", 0, "Seed of the sensor noise (0 .. 2^31-1): same seed, same noise"),
    param!(String "sensors.attitude", "none", &["none", "uniform", "gaussian"],
        "Attitude noise on phi, theta, psi: none, uniform (+-sensors.attitude_bound) or gaussian (sensors.attitude_sigma)"),
    param!(Real "sensors.attitude_bound", Some("rad"), 0.03, "Bound of the uniform attitude noise (the paper's IMU: 0.03 rad)"),
    param!(Real "sensors.attitude_sigma", Some("rad"), 0.01, "Standard deviation of the Gaussian attitude noise"),
    param!(Real "sensors.position_sigma", Some("m"), 0.0, "Standard deviation of the position noise on x, y, z"),
    param!(Real "sensors.velocity_sigma", Some("m/s"), 0.0, "Standard deviation of the velocity noise"),
    param!(Real "sensors.rate_sigma", Some("rad/s"), 0.0, "Standard deviation of the Euler-rate noise"),
    param!(Boolean "actuators.enabled", false, "Model four rotors (mixer, thrust limits, motor lag) between U1-U4 and the body"),
    param!(String "actuators.layout", "plus", &["plus", "x"], "Rotor layout: plus or x"),
    param!(Real "actuators.thrust_min", Some("N"), 0.0, "Lower thrust limit per rotor"),
    param!(Real "actuators.thrust_max", Some("N"), 15.0, "Upper thrust limit per rotor"),
    param!(Real "actuators.tau", Some("s"), 0.02, "Motor time constant of the first-order lag (0: none)"),
    param!(Real "actuators.drag_torque", Some("m"), 0.016, "Rotor drag torque per newton of thrust kQ/kT"),
    param!(String "actuators.desaturation", "yaw-first", &["yaw-first", "clip"],
        "When a rotor saturates: yaw-first (reduce U4, keep U1-U3, then clamp) or clip (clamp each rotor)"),
    param!(Real "mismatch.mass", None, 1.0, "True mass / plant.m"),
    param!(Real "mismatch.inertia", None, 1.0, "True inertias / plant.ix, iy, iz"),
    param!(Real "mismatch.disturbance", None, 1.0, "Factor on every disturbance term"),
    out!(
        "F_contact",
        "N",
        Dependencies::None,
        "True normal contact force at the tool tip (0 without contact)",
        |m| outputs::truth(m).map(|t| t.contact)
    ),
    out!(
        "F_meas",
        "N",
        Dependencies::None,
        "The board sensor's reading of the contact force (held between sensor samples, with noise)",
        |m| outputs::truth(m).map(|t| t.measured)
    ),
    param!(Integer "fmu.max_samples_per_step", crate::params::MAX_SAMPLES_DEFAULT,
        "Most sample periods h one fmi2DoStep may integrate (>= 1); a longer step returns fmi2Error"),
];

/// Number of variables of the second interface (GUID [`super::guid::GUID_V2`]): the parameters of
/// the third (variable communication steps) follow them.
pub const V2_VARIABLES: usize = 97;

/// Number of variables of the first interface (GUID [`super::guid::GUID_V1`]): the contact and
/// realism parameters and the contact-force outputs of the second follow them.
pub const V1_VARIABLES: usize = 60;
