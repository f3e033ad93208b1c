//! What `modelDescription.xml` tells a tool beyond the variables, checked against independent
//! expectations: `min`/`max` of the parameters are the validator's bounds (observer gains < 0,
//! exponents odd ≥ 1, gains ≥ 0, masses > 0, as `Bound` of each law's gain table and the
//! scenario checks say) and admit every start value; every name follows the `structured`
//! naming grammar of FMI 2.0 §2.2.9; the initial unknowns list their dependencies; the
//! generation tool, date, author, license and copyright come from the crate metadata and
//! `SOURCE_DATE_EPOCH`, reproducibly.

use amsim_controller::law::param::Bound;
use amsim_controller::Scenario;
use amsim_fmi2::description::{model_description, model_description_at};
use amsim_fmi2::variable::{Access, Causality};
use amsim_fmi2::{Bounds, Model, VariableTable};
use amsim_fmu_models::{ControllerFmu, PlantFmu};

fn bounds_of<M: VariableTable>(name: &str) -> Bounds {
    let vr = M::variables()
        .iter()
        .position(|v| v.name == name)
        .unwrap_or_else(|| panic!("no variable {name}"));
    M::bounds(vr)
}

const TINY: f64 = 5e-324;

#[test]
fn parameter_bounds_are_the_validator_bounds() {
    let b = bounds_of::<ControllerFmu>;
    for eta in ["eta1", "eta2", "eta3", "eta4"] {
        let got = b(&format!("observer.{eta}"));
        assert_eq!(
            got,
            Bounds {
                min: None,
                max: Some(-TINY)
            },
            "{eta}: < 0"
        );
    }
    // Every law gain: the bound of its own table.
    for p in Scenario::paper().gain_params() {
        let want = match p.bound {
            Bound::NonNegative => Bounds {
                min: Some(0.0),
                max: None,
            },
            Bound::Positive => Bounds {
                min: Some(TINY),
                max: None,
            },
            Bound::Negative => Bounds {
                min: None,
                max: Some(-TINY),
            },
            Bound::OddPositive => Bounds {
                min: Some(1.0),
                max: None,
            },
        };
        assert_eq!(b(p.key), want, "{}", p.key);
    }
    assert_eq!(
        b("cngftsm.position.p"),
        Bounds {
            min: Some(1.0),
            max: None
        }
    );
    assert_eq!(b("cngftsm.position.lambda").min, Some(0.0));
    assert_eq!(
        b("plant.m"),
        Bounds {
            min: Some(TINY),
            max: None
        }
    );
    assert_eq!(
        b("simulation.h"),
        Bounds {
            min: Some(1e-6),
            max: Some(1.0)
        }
    );
    assert_eq!(
        b("fmu.max_samples_per_step"),
        Bounds {
            min: Some(1.0),
            max: Some(1e8)
        }
    );
    // Unbounded values and non-parameters have none.
    assert_eq!(b("reference.x_d"), Bounds::NONE);
    assert_eq!(b("x"), Bounds::NONE);
    assert_eq!(b("U1"), Bounds::NONE);
    let p = bounds_of::<PlantFmu>;
    assert_eq!(
        p("plant.m"),
        Bounds {
            min: Some(TINY),
            max: None
        }
    );
    assert_eq!(
        p("simulation.substeps"),
        Bounds {
            min: Some(1.0),
            max: Some(1000.0)
        }
    );
    assert_eq!(p("sensors.position_sigma").min, Some(0.0));
}

fn starts_within_bounds<M: Model>() {
    for (vr, v) in M::variables().iter().enumerate() {
        let start = match v.access {
            Access::Real { start, .. } => start,
            Access::Integer { start, .. } => f64::from(start),
            _ => continue,
        };
        let b = M::bounds(vr);
        assert!(b.admits(start), "{}: start {start} outside {b:?}", v.name);
        if let Access::Integer { .. } = v.access {
            for m in [b.min, b.max].into_iter().flatten() {
                assert_eq!(m.fract(), 0.0, "{}: integer bound {m}", v.name);
            }
        }
    }
}

#[test]
fn start_values_lie_within_the_bounds_and_the_xml_declares_them() {
    starts_within_bounds::<ControllerFmu>();
    starts_within_bounds::<PlantFmu>();
    let xml = model_description::<ControllerFmu>();
    let line = xml
        .lines()
        .find(|l| l.contains(r#"name="cngftsm.position.p""#))
        .unwrap();
    assert!(line.contains(r#"<Integer min="1" start="#), "{line}");
    let line = xml
        .lines()
        .find(|l| l.contains(r#"name="observer.eta1""#))
        .unwrap();
    assert!(line.contains(r#"max="-5e-324""#), "{line}");
    assert!(line.contains(r#"variability="fixed""#), "{line}");
    let line = xml
        .lines()
        .find(|l| l.contains(r#"name="cngftsm.position.lambda""#))
        .unwrap();
    assert!(
        line.contains(r#"variability="tunable""#) && line.contains(r#"min="0.0""#),
        "{line}"
    );
}

/// FMI 2.0 §2.2.9 `structured` names without `der(...)` or quoted parts: `bname[i,j].bname…`,
/// a bname a letter or `_` followed by letters, digits and `_`.
fn is_structured(name: &str) -> bool {
    name.split('.').all(|part| {
        let (base, index) = match part.find('[') {
            Some(i) => (&part[..i], Some(&part[i..])),
            None => (part, None),
        };
        let mut chars = base.chars();
        let first_ok = chars
            .next()
            .is_some_and(|c| c.is_ascii_alphabetic() || c == '_');
        let rest_ok = chars.all(|c| c.is_ascii_alphanumeric() || c == '_');
        let index_ok = index.is_none_or(|ix| {
            ix.strip_prefix('[')
                .and_then(|s| s.strip_suffix(']'))
                .is_some_and(|inner| {
                    inner
                        .split(',')
                        .all(|n| !n.is_empty() && n.bytes().all(|b| b.is_ascii_digit()))
                })
        });
        first_ok && rest_ok && index_ok
    })
}

#[test]
fn names_follow_the_structured_convention() {
    assert!(is_structured("a.b_c[1].d[2,3]"));
    assert!(!is_structured("a..b") && !is_structured("1a") && !is_structured("a-b"));
    for name in ControllerFmu::variables()
        .iter()
        .map(|v| v.name)
        .chain(PlantFmu::variables().iter().map(|v| v.name))
    {
        assert!(is_structured(name), "{name} is not a structured name");
    }
    for xml in [
        model_description::<ControllerFmu>(),
        model_description::<PlantFmu>(),
    ] {
        assert!(xml.contains(r#"variableNamingConvention="structured""#));
    }
}

fn dependencies(xml: &str, section: &str, index: usize) -> Vec<usize> {
    let part = xml
        .split(&format!("<{section}>"))
        .nth(1)
        .unwrap()
        .split(&format!("</{section}>"))
        .next()
        .unwrap();
    let line = part
        .lines()
        .find(|l| l.contains(&format!(r#"<Unknown index="{index}" "#)))
        .unwrap_or_else(|| panic!("no {section} entry for {index}"));
    let deps = line
        .split("dependencies=\"")
        .nth(1)
        .unwrap()
        .split('"')
        .next()
        .unwrap();
    deps.split(' ')
        .filter(|s| !s.is_empty())
        .map(|s| s.parse().unwrap())
        .collect()
}

fn index_of<M: VariableTable>(name: &str) -> usize {
    M::variables().iter().position(|v| v.name == name).unwrap() + 1
}

#[test]
fn initial_unknowns_list_their_dependencies() {
    // The controller's command at initialization: every parameter and every input.
    let xml = model_description::<ControllerFmu>();
    let deps = dependencies(&xml, "InitialUnknowns", index_of::<ControllerFmu>("U1"));
    let vars = ControllerFmu::variables();
    let want: Vec<usize> = (1..=vars.len())
        .filter(|i| {
            matches!(
                vars[i - 1].causality,
                Causality::Parameter | Causality::Input
            )
        })
        .collect();
    assert_eq!(deps, want);
    assert!(deps.contains(&index_of::<ControllerFmu>("x")));
    assert!(deps.contains(&index_of::<ControllerFmu>("cngftsm.position.lambda")));
    // The plant's state: its parameters only, not its inputs U1–U4 (no algebraic loop at
    // initialization); its horizontal thrust also U1.
    let xml = model_description::<PlantFmu>();
    let deps = dependencies(&xml, "InitialUnknowns", index_of::<PlantFmu>("x"));
    assert!(!deps.is_empty());
    assert!(deps
        .iter()
        .all(|&i| PlantFmu::variables()[i - 1].causality == Causality::Parameter));
    let deps = dependencies(&xml, "InitialUnknowns", index_of::<PlantFmu>("Fx_thrust"));
    assert!(deps.contains(&index_of::<PlantFmu>("U1")));
    // Every output is an initial unknown.
    let outputs = PlantFmu::variables()
        .iter()
        .filter(|v| v.causality == Causality::Output)
        .count();
    let section = xml.split("<InitialUnknowns>").nth(1).unwrap();
    assert_eq!(section.matches("<Unknown").count(), outputs);
}

#[test]
fn generation_metadata_comes_from_cargo_and_source_date_epoch() {
    let a = model_description_at::<ControllerFmu>(Some("1704067200"));
    let b = model_description_at::<ControllerFmu>(Some("1704067200"));
    assert_eq!(a, b, "two descriptions with one SOURCE_DATE_EPOCH differ");
    assert!(a.contains(r#"generationDateAndTime="2024-01-01T00:00:00Z""#));
    let undated = model_description_at::<ControllerFmu>(None);
    assert!(!undated.contains("generationDateAndTime"));
    assert_eq!(undated, model_description_at::<ControllerFmu>(None));
    let version = env!("CARGO_PKG_VERSION");
    for xml in [&a, &model_description_at::<PlantFmu>(None)] {
        assert!(xml.contains(&format!(r#"generationTool="amsim {version}""#)));
        assert!(xml.contains(&format!(r#"version="{version}""#)));
        assert!(xml.contains(&format!(r#"author="{}""#, env!("CARGO_PKG_AUTHORS"))));
        assert!(xml.contains(&format!(r#"license="{}""#, env!("CARGO_PKG_LICENSE"))));
        assert!(xml.contains(r#"copyright="Copyright (c) "#));
    }
}
