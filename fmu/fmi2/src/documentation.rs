//! `documentation/index.html`: every variable of a model in one table (from the same variable
//! table as the XML).

use crate::description::{dependency_indices, escape};
use crate::model::Model;
use crate::variable::{format_real, Bounds, Causality};
use std::fmt::Write;

/// The documentation page of model `M`; `intro` is HTML inserted before the table.
pub fn documentation<M: Model>(intro: &str) -> String {
    let info = M::INFO;
    let mut h = String::new();
    let _ = write!(
        h,
        "<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\"><title>{name}</title>\
<style>body{{font-family:sans-serif;margin:2em}}table{{border-collapse:collapse}}\
td,th{{border:1px solid #ccc;padding:2px 6px;text-align:left;vertical-align:top}}\
code{{white-space:nowrap}}</style></head><body>\n<h1>{name}</h1>\n<p>{descr}</p>\n\
<p>FMI 2.0 Co-Simulation, model identifier <code>{id}</code>, GUID <code>{guid}</code>. \
Default experiment: {t0} s to {t1} s with a communication step of {dt} s.</p>\n{intro}\n\
<h2>Variables</h2>\n<table>\n<tr><th>#</th><th>value reference</th><th>name</th><th>type</th>\
<th>causality</th><th>variability</th><th>unit</th><th>start</th><th>range</th>\
<th>direct dependencies</th>\
<th>description</th></tr>\n",
        name = escape(info.model_name),
        descr = escape(info.description),
        id = escape(info.model_identifier),
        guid = escape(info.guid),
        t0 = info.default_experiment.0,
        t1 = info.default_experiment.1,
        dt = info.default_experiment.2,
    );
    let vars = M::variables();
    for (vr, v) in vars.iter().enumerate() {
        let deps = if v.causality == Causality::Output {
            let d = dependency_indices(v);
            if d.is_empty() {
                "none".to_string()
            } else if d.len()
                == vars
                    .iter()
                    .filter(|x| x.causality == Causality::Input)
                    .count()
            {
                "all inputs".to_string()
            } else {
                d.iter()
                    .map(|i| vars[i - 1].name)
                    .collect::<Vec<_>>()
                    .join(", ")
            }
        } else {
            String::new()
        };
        let start = if v.has_start() {
            format!("<code>{}</code>", escape(&v.start_text()))
        } else {
            String::new()
        };
        let integer = matches!(v.access, crate::variable::Access::Integer { .. });
        let range = escape(&range_text(M::bounds(vr), integer));
        let _ = writeln!(
            h,
            "<tr><td>{}</td><td>{vr}</td><td><code>{}</code></td><td>{}</td><td>{}</td><td>{}</td>\
<td>{}</td><td>{start}</td><td>{range}</td><td>{}</td><td>{}</td></tr>",
            vr + 1,
            escape(v.name),
            v.var_type().xml(),
            v.causality.xml(),
            v.variability.xml(),
            escape(v.unit().unwrap_or("")),
            escape(&deps),
            escape(v.description),
        );
    }
    h.push_str("</table>\n</body></html>\n");
    h
}

/// The bounds as a reader wants them: `> 0` and `< 0` for the smallest positive and largest
/// negative value (an open bound at zero), `≥ a`, `≤ b`, `a … b`, or nothing (whole numbers
/// for an Integer).
fn range_text(b: Bounds, integer: bool) -> String {
    let tiny = f64::from_bits(1);
    let f = |x: f64| {
        if integer {
            format!("{}", x as i64)
        } else {
            format_real(x)
        }
    };
    match (b.min, b.max) {
        (Some(m), None) if m == tiny => "> 0".to_string(),
        (None, Some(m)) if m == -tiny => "< 0".to_string(),
        (Some(a), None) => format!("≥ {}", f(a)),
        (None, Some(b)) => format!("≤ {}", f(b)),
        (Some(a), Some(b)) => format!("{} … {}", f(a), f(b)),
        (None, None) => String::new(),
    }
}

#[cfg(test)]
mod tests {
    use super::{range_text, Bounds};

    #[test]
    fn ranges_read_as_bounds() {
        let b = |min, max| range_text(Bounds { min, max }, false);
        assert_eq!(b(Some(5e-324), None), "> 0");
        assert_eq!(b(None, Some(-5e-324)), "< 0");
        assert_eq!(b(Some(0.0), None), "≥ 0.0");
        assert_eq!(b(Some(1e-6), Some(1.0)), "1e-6 … 1.0");
        assert_eq!(b(None, None), "");
        assert_eq!(
            range_text(
                Bounds {
                    min: Some(1.0),
                    max: Some(1e8)
                },
                true
            ),
            "1 … 100000000"
        );
    }
}
