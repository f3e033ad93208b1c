//! amsim's CSV spelling (src/csv.rs `RowFormatter`, docs/performance.md#csv): `zmij`'s
//! shortest round-trip digits with a trailing `.0` dropped (`5`, `0`, `-0`), exponent form
//! below 1e-5 and from 1e16 on (`1.5e-7`, `2.5e+16`), `NaN`, `inf`, `-inf`; cells separated by
//! `,`, a row ended by `\n`. The same crate and rule as amsim's writer, so a tap's file equals
//! amsim's CSV byte for byte (tests/ipc_c_tap.rs).

use amsim_controller::sample::COLUMNS;

/// Append `v` in amsim's CSV spelling.
pub fn push_f64(buf: &mut zmij::Buffer, out: &mut Vec<u8>, v: f64) {
    let s = buf.format(v).as_bytes();
    let s = s.strip_suffix(b".0").unwrap_or(s);
    out.extend_from_slice(s);
}

/// Append `row` as one CSV line (with its newline).
pub fn push_row(out: &mut Vec<u8>, row: &[f64]) {
    let mut buf = zmij::Buffer::new();
    for (i, v) in row.iter().enumerate() {
        if i > 0 {
            out.push(b',');
        }
        push_f64(&mut buf, out, *v);
    }
    out.push(b'\n');
}

/// The CSV header line (MODEL.md §9) with its newline.
pub fn header() -> String {
    COLUMNS.join(",") + "\n"
}

#[cfg(test)]
mod tests {
    use super::*;

    fn spell(v: f64) -> String {
        let mut out = Vec::new();
        push_f64(&mut zmij::Buffer::new(), &mut out, v);
        String::from_utf8(out).unwrap()
    }

    #[test]
    fn spellings_follow_amsims_rule_and_round_trip() {
        for (v, s) in [
            (5.0, "5"),
            (0.0, "0"),
            (-0.0, "-0"),
            (1e-5, "0.00001"),
            (1.5e-7, "1.5e-7"),
            (2.5e16, "2.5e+16"),
            (f64::NAN, "NaN"),
            (f64::NEG_INFINITY, "-inf"),
        ] {
            assert_eq!(spell(v), s);
        }
        for v in [0.1 + 0.2, f64::MIN_POSITIVE, 5e-324, f64::MAX, -1.0 / 3.0] {
            assert_eq!(spell(v).parse::<f64>().unwrap().to_bits(), v.to_bits());
        }
        let mut line = Vec::new();
        push_row(&mut line, &[1.0, -0.5, 1e-7]);
        assert_eq!(line, b"1,-0.5,1e-7\n");
        assert!(header().starts_with("t,") && header().ends_with('\n'));
    }
}
