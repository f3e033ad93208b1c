//! `SOURCE_DATE_EPOCH` → the ZIP timestamp of every entry (1980-01-01 00:00:00 if unset).

use anyhow::{Context, Result};

pub use amsim_fmi2::description::civil_from_days;

/// The timestamp to store, from `SOURCE_DATE_EPOCH` (clamped to the ZIP range 1980–2107).
pub fn zip_time() -> Result<zip::DateTime> {
    let secs: i64 = match std::env::var("SOURCE_DATE_EPOCH") {
        Ok(v) if !v.trim().is_empty() => v
            .trim()
            .parse()
            .with_context(|| format!("SOURCE_DATE_EPOCH={v:?} is not a whole number of seconds"))?,
        _ => 315_532_800,
    };
    let secs = secs.clamp(315_532_800, 4_354_819_198);
    let (y, mo, d) = civil_from_days(secs.div_euclid(86_400));
    let rem = secs.rem_euclid(86_400);
    zip::DateTime::from_date_and_time(
        y as u16,
        mo,
        d,
        (rem / 3600) as u8,
        (rem / 60 % 60) as u8,
        (rem % 60) as u8,
    )
    .map_err(|e| anyhow::anyhow!("SOURCE_DATE_EPOCH {secs} out of the ZIP range: {e}"))
}

#[cfg(test)]
mod tests {
    use super::civil_from_days;

    #[test]
    fn known_dates() {
        assert_eq!(civil_from_days(0), (1970, 1, 1));
        assert_eq!(civil_from_days(3652), (1980, 1, 1));
        assert_eq!(civil_from_days(19_723), (2024, 1, 1));
        assert_eq!(civil_from_days(19_782), (2024, 2, 29));
    }
}
