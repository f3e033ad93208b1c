//! The one source of transcendental functions for the model (plant, controller, FMUs, IPC
//! nodes, the CLI's metrics): the same bits on every CPU and operating system.
//!
//! The platform's `f64::sin`, `cos`, `powf`, … call the C library, and glibc picks FMA or
//! non-FMA variants of them at run time from the CPU, so the same binary gave other last bits
//! on a CPU without FMA (and other C libraries give others again). Everything here is the
//! [`libm`] crate instead: a pure-Rust port of musl's libm (fdlibm algorithms), plain IEEE-754
//! double arithmetic compiled by rustc, which never contracts `a * b + c` into an FMA. With its
//! default `arch` feature the only hardware instruction these functions reach is the square
//! root (`sqrtsd` on x86_64, `fsqrt` on aarch64, inside `asin`, `acos`, `pow`, `hypot`), which
//! IEEE 754 defines to be correctly rounded, so it equals the software one bit for bit (libm's
//! run-time-detected `fma` is never called by the functions below). See docs/determinism.md.
//!
//! What stays native, because its result is exact by IEEE 754 (the same on every conforming
//! CPU): `+ − × ÷`, `sqrt`, `abs`, `copysign`, `floor`, `ceil`, `round`, `trunc`, `min`, `max`,
//! `clamp`, `%`, integer ↔ float conversions. [`powi`] is here rather than `f64::powi`, whose
//! result depends on whether LLVM expands it inline or calls compiler-rt's `__powidf2`
//! (optimisation level, constant exponent); ours is one fixed sequence of multiplications.
//!
//! `clippy.toml` at the workspace root forbids the `f64` methods this module replaces, so a
//! new `x.sin()` fails `cargo clippy`. Do not use `f64::mul_add` in the model either: it is
//! exact, but a software fallback on CPUs without FMA is very slow and it changes results
//! against the unfused expression.

/// Sine of `x` (radians).
#[inline]
pub fn sin(x: f64) -> f64 {
    libm::sin(x)
}

/// Cosine of `x` (radians).
#[inline]
pub fn cos(x: f64) -> f64 {
    libm::cos(x)
}

/// `(sin x, cos x)`, bit for bit the values of [`sin`] and [`cos`] (one argument reduction).
#[inline]
pub fn sin_cos(x: f64) -> (f64, f64) {
    libm::sincos(x)
}

/// Tangent of `x` (radians).
#[inline]
pub fn tan(x: f64) -> f64 {
    libm::tan(x)
}

/// Arcsine of `x` in `[-π/2, π/2]` (NaN outside `[-1, 1]`).
#[inline]
pub fn asin(x: f64) -> f64 {
    libm::asin(x)
}

/// Arccosine of `x` in `[0, π]` (NaN outside `[-1, 1]`).
#[inline]
pub fn acos(x: f64) -> f64 {
    libm::acos(x)
}

/// Arctangent of `x` in `(-π/2, π/2)`.
#[inline]
pub fn atan(x: f64) -> f64 {
    libm::atan(x)
}

/// Four-quadrant arctangent of `y / x` in `[-π, π]` (argument order of `y.atan2(x)`).
#[inline]
pub fn atan2(y: f64, x: f64) -> f64 {
    libm::atan2(y, x)
}

/// `e^x`.
#[inline]
pub fn exp(x: f64) -> f64 {
    libm::exp(x)
}

/// `e^x − 1`, accurate near `x = 0`.
#[inline]
pub fn exp_m1(x: f64) -> f64 {
    libm::expm1(x)
}

/// Natural logarithm of `x`.
#[inline]
pub fn ln(x: f64) -> f64 {
    libm::log(x)
}

/// Base-2 logarithm of `x`.
#[inline]
pub fn log2(x: f64) -> f64 {
    libm::log2(x)
}

/// Base-10 logarithm of `x`.
#[inline]
pub fn log10(x: f64) -> f64 {
    libm::log10(x)
}

/// `x^y` for a real exponent.
#[inline]
pub fn powf(x: f64, y: f64) -> f64 {
    libm::pow(x, y)
}

/// `x^n` for an integer exponent by binary exponentiation, the sequence of compiler-rt's
/// `__powidf2`: `powi(x, 2)` is `x * x`, `powi(x, 3)` is `x * (x * x)`, a negative `n` is
/// `1 / x^|n|`. Exact whenever the result is (powers of two in range).
#[inline]
pub fn powi(x: f64, n: i32) -> f64 {
    let mut base = x;
    let mut e = n.unsigned_abs();
    let mut r = 1.0;
    loop {
        if e & 1 == 1 {
            r *= base;
        }
        e >>= 1;
        if e == 0 {
            break;
        }
        base *= base;
    }
    if n < 0 {
        1.0 / r
    } else {
        r
    }
}

/// `√(x² + y²)` without undue overflow or underflow.
#[inline]
pub fn hypot(x: f64, y: f64) -> f64 {
    libm::hypot(x, y)
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::{FRAC_PI_2, FRAC_PI_4, FRAC_PI_6, LN_2, PI};

    /// The values are pinned bit for bit: these are what every machine must compute. The
    /// expected bits are the correctly rounded results where musl's libm achieves them (checked
    /// against the constants of `std::f64::consts`, which are correctly rounded).
    #[test]
    fn known_values_are_bit_exact() {
        assert_eq!(sin(0.0).to_bits(), 0.0f64.to_bits());
        assert_eq!(cos(0.0), 1.0);
        assert_eq!(atan(1.0), FRAC_PI_4);
        assert_eq!(atan2(1.0, 0.0), FRAC_PI_2);
        assert_eq!(atan2(0.0, -1.0), PI);
        assert_eq!(asin(1.0), FRAC_PI_2);
        assert_eq!(asin(0.5), FRAC_PI_6);
        assert_eq!(acos(-1.0), PI);
        assert_eq!(exp(0.0), 1.0);
        assert_eq!(ln(2.0), LN_2);
        assert_eq!(log2(1024.0), 10.0);
        assert_eq!(log10(1e-3), -3.0);
        assert_eq!(powf(2.0, 0.5), std::f64::consts::SQRT_2);
        assert_eq!(hypot(3.0, 4.0), 5.0);
        assert_eq!(tan(FRAC_PI_4), 0.9999999999999999);
        assert_eq!(exp_m1(1e-300), 1e-300);
    }

    /// Pins a few hundred values of each function by a hash of their bits: a change of libm
    /// version or of this module that moves any last bit fails here before it moves the
    /// golden trajectories.
    #[test]
    fn the_bits_of_many_values_are_pinned() {
        let mut h: u64 = 0xcbf2_9ce4_8422_2325;
        let mut eat = |v: f64| {
            for b in v.to_bits().to_le_bytes() {
                h = (h ^ u64::from(b)).wrapping_mul(0x0100_0000_01b3);
            }
        };
        for i in 0..500 {
            let x = (i as f64 - 250.0) * 0.0137 + 1e-3;
            let (s, c) = sin_cos(x);
            eat(s);
            eat(c);
            eat(tan(x));
            eat(atan(x));
            eat(atan2(x, 0.7 - x));
            eat(asin(x / 4.0));
            eat(acos(x / 4.0));
            eat(exp(x));
            eat(exp_m1(x / 8.0));
            eat(ln(x.abs()));
            eat(log2(x.abs()));
            eat(log10(x.abs()));
            eat(powf(x.abs(), 2.0 / 3.0));
            eat(powf(x.abs(), 1.5));
            eat(powi(x, 3));
            eat(hypot(x, 1.0));
        }
        assert_eq!(format!("{h:016x}"), "2aa84949f0f2a9d3");
    }

    #[test]
    fn sin_cos_is_sin_and_cos() {
        let mut x = 0.123_f64;
        for _ in 0..10_000 {
            x = (x * 7.77 + 0.31) % 6.0 - 3.0;
            let (s, c) = sin_cos(x);
            assert_eq!(s.to_bits(), sin(x).to_bits());
            assert_eq!(c.to_bits(), cos(x).to_bits());
        }
    }

    #[test]
    fn powi_is_repeated_multiplication() {
        for x in [0.3, -1.7, 2.5e-3, 1e10] {
            assert_eq!(powi(x, 0), 1.0);
            assert_eq!(powi(x, 1), x);
            assert_eq!(powi(x, 2), x * x);
            assert_eq!(powi(x, 3), x * (x * x));
            assert_eq!(powi(x, 4), (x * x) * (x * x));
            assert_eq!(powi(x, -2), 1.0 / (x * x));
        }
        assert_eq!(powi(0.5, 40), 1.0 / 1_099_511_627_776.0);
        assert_eq!(powi(0.5, -3), 8.0);
        assert_eq!(powi(2.0, i32::MIN), 0.0);
    }

    /// Accuracy against the platform library (within a few ulp; bit equality is not expected
    /// and is exactly what this module does not depend on).
    #[test]
    #[allow(clippy::disallowed_methods)]
    fn values_agree_with_the_platform_library_within_a_few_ulp() {
        let ulps = |a: f64, b: f64| (a.to_bits() as i64 - b.to_bits() as i64).unsigned_abs();
        for i in 1..2000 {
            let x = i as f64 * 0.00731 - 7.0;
            assert!(ulps(sin(x), x.sin()) <= 1, "sin {x}");
            assert!(ulps(cos(x), x.cos()) <= 1, "cos {x}");
            assert!(ulps(tan(x), x.tan()) <= 2, "tan {x}");
            assert!(ulps(atan(x), x.atan()) <= 1, "atan {x}");
            assert!(ulps(atan2(x, 1.3), x.atan2(1.3)) <= 2, "atan2 {x}");
            assert!(ulps(exp(x), x.exp()) <= 1, "exp {x}");
            assert!(ulps(exp_m1(x), x.exp_m1()) <= 1, "exp_m1 {x}");
            let a = x.abs();
            assert!(ulps(ln(a), a.ln()) <= 1, "ln {x}");
            assert!(ulps(log2(a), a.log2()) <= 1, "log2 {x}");
            assert!(ulps(log10(a), a.log10()) <= 2, "log10 {x}");
            assert!(ulps(powf(a, 5.0 / 3.0), a.powf(5.0 / 3.0)) <= 1, "powf {x}");
            assert!(ulps(asin(x / 8.0), (x / 8.0).asin()) <= 1, "asin {x}");
            assert!(ulps(acos(x / 8.0), (x / 8.0).acos()) <= 1, "acos {x}");
            assert!(ulps(hypot(x, 0.3), x.hypot(0.3)) <= 1, "hypot {x}");
            assert!(ulps(powi(x, 3), x.powi(3)) <= 1, "powi {x}");
        }
    }
}
