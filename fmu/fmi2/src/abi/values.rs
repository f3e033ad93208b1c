//! `fmi2Get*` / `fmi2Set*`: value references checked against the variable table (existence,
//! type, causality, life-cycle state, finiteness) before anything is stored.

use super::entry::{guard, opt_str, slice_in, slice_out};
use crate::error::ModelError;
use crate::instance::{Failure, Instance};
use crate::lifecycle as lc;
use crate::model::Model;
use crate::types::*;
use crate::variable::{Access, VarType, Variable};
use std::ffi::CString;
use std::mem::MaybeUninit;

/// The value references and value slots of a get/set call of `n` values, or the error for
/// NULL arrays.
fn arrays<V>(
    n: usize,
    vrs: Option<&[Fmi2ValueReference]>,
    values: Option<V>,
) -> Result<(&[Fmi2ValueReference], V), Failure> {
    match (vrs, values) {
        (Some(vrs), Some(values)) => Ok((vrs, values)),
        _ => Err(Failure::Error(format!(
            "NULL value-reference or value array for {n} values"
        ))),
    }
}

macro_rules! getter {
    ($(#[$doc:meta])* $fn:ident, $name:literal, $ty:ty, $vt:ident, $conv:expr, $fast:expr,
     $check:expr) => {
        $(#[$doc])*
        ///
        /// # Safety
        /// `vr` and `value` must point to `n` elements (or `n == 0`); `c` as for [`guard`].
        pub unsafe fn $fn<M: Model>(
            c: Fmi2Component,
            vr: *const Fmi2ValueReference,
            n: usize,
            value: *mut $ty,
        ) -> Fmi2Status {
            // SAFETY: by the contract `vr` is NULL or holds `n` value references.
            let vrs = unsafe { slice_in(vr, n) };
            // SAFETY: by the contract `value` is NULL or holds `n` writable slots, apart from
            // `vr` (another type).
            let out = unsafe { slice_out(value, n) };
            let body = |inst: &mut Instance<M>| {
                let (vrs, out) = arrays(n, vrs, out)?;
                #[allow(clippy::redundant_closure_call)]
                if ($fast)(inst, vrs, &mut *out)? {
                    return Ok(Fmi2Status::Ok);
                }
                for (slot, &r) in out.iter_mut().zip(vrs) {
                    let var = Instance::<M>::variable(r, VarType::$vt)?;
                    let Access::$vt { get, .. } = &var.access else {
                        unreachable!("type checked by variable()")
                    };
                    let v = get(&mut inst.model, r).map_err(|e| value_error(var.name, r, &e))?;
                    #[allow(clippy::redundant_closure_call)]
                    ($check)(var.name, r, &v)?;
                    #[allow(clippy::redundant_closure_call)]
                    slot.write(($conv)(v));
                }
                Ok(Fmi2Status::Ok)
            };
            // SAFETY: `c` is passed on under this function's own contract, which is `guard`'s.
            unsafe { guard::<M>(c, $name, lc::GET_VALUES, body) }
        }
    };
}

getter!(
    /// `fmi2GetReal` (with the direct path of [`Model::REAL_OUTPUT_BLOCK`]): a value that is
    /// not finite (an output that overflowed, e.g. `F` with `plant.m = 1e308`) is never handed
    /// out — the call fails with `fmi2Error` naming the variable.
    get_real, "fmi2GetReal", f64, Real, |v: f64| v, fast_get_real::<M>, finite_real);
getter!(
    /// `fmi2GetInteger`.
    get_integer, "fmi2GetInteger", Fmi2Integer, Integer, |v: i32| v, no_fast_path::<M, Fmi2Integer>,
    any_value::<i32>);
getter!(
    /// `fmi2GetBoolean`.
    get_boolean, "fmi2GetBoolean", Fmi2Boolean, Boolean, |v: bool| v as Fmi2Boolean,
    no_fast_path::<M, Fmi2Boolean>, any_value::<bool>);

/// Every value of this type can be handed out.
#[inline]
fn any_value<T>(_: &str, _: u32, _: &T) -> Result<(), Failure> {
    Ok(())
}

/// A real value is handed out only if it is finite.
#[inline]
fn finite_real(name: &str, r: u32, v: &f64) -> Result<(), Failure> {
    if v.is_finite() {
        Ok(())
    } else {
        Err(non_finite_output(name, r, *v))
    }
}

/// The failure of a get whose value `v` of `name` (value reference `r`) is not finite.
#[cold]
#[inline(never)]
fn non_finite_output(name: &str, r: u32, v: f64) -> Failure {
    Failure::Error(format!(
        "`{name}` (value reference {r}) became non-finite ({v}): the parameters or inputs \
         drive the model out of the range of f64"
    ))
}

/// Where the references of a call lie relative to a direct block `(first, count)`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Placement {
    /// Consecutive references `first + start, first + start + 1, …`, all in the block (the
    /// master's batched call): one slice copy.
    Run(usize),
    /// Every reference in the block, in any order or repeated.
    Scattered,
    /// Not served by the block (a reference outside it, an empty call, or no block).
    Outside,
}

/// Where `vrs` lies in the block `(first, count)` (a call with no references takes the table
/// path, which has nothing to do).
#[inline]
fn placement(vrs: &[Fmi2ValueReference], (first, count): (u32, u32)) -> Placement {
    let Some(&r0) = vrs.first() else {
        return Placement::Outside;
    };
    if count == 0 {
        return Placement::Outside;
    }
    let start = r0.wrapping_sub(first);
    // Branch-free (it vectorises): reference i is r0 + i.
    let mut consecutive = true;
    for (i, &r) in vrs.iter().enumerate() {
        consecutive &= r.wrapping_sub(i as u32) == r0;
    }
    if consecutive && u64::from(start) + vrs.len() as u64 <= u64::from(count) {
        Placement::Run(start as usize)
    } else if vrs.iter().all(|&r| r.wrapping_sub(first) < count) {
        Placement::Scattered
    } else {
        Placement::Outside
    }
}

/// Whether every value is finite, in one branch-free pass (`v · 0` is ±0 exactly for finite
/// `v`, NaN for infinities and NaN).
#[inline]
fn all_finite(values: &[f64]) -> bool {
    let mut ok = true;
    for &v in values {
        ok &= v * 0.0 == 0.0;
    }
    ok
}

/// The types without a direct path.
#[inline]
fn no_fast_path<M: Model, T>(
    _: &mut Instance<M>,
    _: &[Fmi2ValueReference],
    _: &mut [MaybeUninit<T>],
) -> Result<bool, Failure> {
    Ok(false)
}

/// `fmi2GetReal` of references that all lie in [`Model::REAL_OUTPUT_BLOCK`]: read them from
/// [`Model::real_output_values`] into `out` (one slot per reference; `Ok(false)`: not served
/// here, use the variable table). A requested value that is not finite fails the call naming
/// it, as the table path does.
#[inline]
fn fast_get_real<M: Model>(
    inst: &mut Instance<M>,
    vrs: &[Fmi2ValueReference],
    out: &mut [MaybeUninit<f64>],
) -> Result<bool, Failure> {
    let block = M::REAL_OUTPUT_BLOCK;
    let place = placement(vrs, block);
    if place == Placement::Outside {
        return Ok(false);
    }
    let values = match inst.model.real_output_values() {
        Ok(v) if v.len() == block.1 as usize => v,
        Ok(_) => return Ok(false),
        Err(e) => {
            let r = vrs.first().copied().unwrap_or(block.0);
            let name = M::variables().get(r as usize).map_or("?", |v| v.name);
            return Err(value_error(name, r, &e));
        }
    };
    if let Placement::Run(start) = place {
        // In the block (checked by `placement`): `start + vrs.len() <= count`.
        let src = &values[start..start + vrs.len()];
        if all_finite(src) {
            for (slot, &v) in out.iter_mut().zip(src) {
                slot.write(v);
            }
            return Ok(true);
        }
    }
    for (slot, &r) in out.iter_mut().zip(vrs) {
        // `r − first < count` was checked by `placement`.
        let v = values[(r - block.0) as usize];
        if !v.is_finite() {
            let name = M::variables().get(r as usize).map_or("?", |v| v.name);
            return Err(non_finite_output(name, r, v));
        }
        slot.write(v);
    }
    Ok(true)
}

/// `fmi2SetReal` of references that all lie in [`Model::REAL_INPUT_BLOCK`]: refuse the call if
/// any value is not finite (storing none), else store them in [`Model::real_input_slots`]
/// (`Ok(false)`: not served here, use the variable table). `values` has one value per
/// reference.
#[inline]
fn fast_set_real<M: Model>(
    inst: &mut Instance<M>,
    vrs: &[Fmi2ValueReference],
    values: &[f64],
) -> Result<bool, Failure> {
    let (first, count) = M::REAL_INPUT_BLOCK;
    let place = placement(vrs, (first, count));
    if place == Placement::Outside {
        return Ok(false);
    }
    if !all_finite(values) {
        let i = values.iter().position(|v| !v.is_finite()).unwrap_or(0);
        let r = vrs[i];
        let name = M::variables().get(r as usize).map_or("?", |v| v.name);
        return Err(bad_value(
            name,
            r,
            format!("non-finite value {} rejected", values[i]),
        ));
    }
    let slots = inst.model.real_input_slots();
    if slots.len() != count as usize {
        return Ok(false);
    }
    match place {
        // In the block (checked by `placement`): `start + vrs.len() <= count`.
        Placement::Run(start) => slots[start..start + values.len()].copy_from_slice(values),
        _ => {
            for (&r, &v) in vrs.iter().zip(values) {
                slots[(r - first) as usize] = v;
            }
        }
    }
    inst.model.real_inputs_stored();
    Ok(true)
}

/// The types without a direct path (setters).
#[inline]
fn no_fast_set<M: Model, T>(
    _: &mut Instance<M>,
    _: &[Fmi2ValueReference],
    _: &[T],
) -> Result<bool, Failure> {
    Ok(false)
}

/// `fmi2GetString`: the returned pointers stay valid until the next `fmi2GetString` call.
///
/// # Safety
/// `vr` and `value` must point to `n` elements; `c` as for [`guard`].
pub unsafe fn get_string<M: Model>(
    c: Fmi2Component,
    vr: *const Fmi2ValueReference,
    n: usize,
    value: *mut Fmi2String,
) -> Fmi2Status {
    // SAFETY: by the contract `vr` is NULL or holds `n` value references.
    let vrs = unsafe { slice_in(vr, n) };
    // SAFETY: by the contract `value` is NULL or holds `n` writable pointer slots.
    let out = unsafe { slice_out(value, n) };
    let body = |inst: &mut Instance<M>| {
        let (vrs, out) = arrays(n, vrs, out)?;
        let mut strings = Vec::with_capacity(n);
        for &r in vrs {
            let var = Instance::<M>::variable(r, VarType::String)?;
            let Access::String { get, .. } = &var.access else {
                unreachable!("type checked by variable()")
            };
            let v = get(&mut inst.model, r).map_err(|e| value_error(var.name, r, &e))?;
            strings.push(CString::new(v.replace('\0', "")).unwrap_or_default());
        }
        inst.strings = strings;
        for (slot, s) in out.iter_mut().zip(&inst.strings) {
            slot.write(s.as_ptr());
        }
        Ok(Fmi2Status::Ok)
    };
    // SAFETY: `c` is passed on under this function's own contract, which is `guard`'s.
    unsafe { guard::<M>(c, "fmi2GetString", lc::GET_VALUES, body) }
}

macro_rules! setter {
    ($(#[$doc:meta])* $fn:ident, $name:literal, $ty:ty, $vt:ident, $conv:expr, $check:expr, $fast:expr) => {
        $(#[$doc])*
        ///
        /// Every value is checked (value reference, type, causality, life-cycle state, and
        /// finiteness for Reals) before any is stored.
        ///
        /// # Safety
        /// `vr` and `value` must point to `n` elements (or `n == 0`); `c` as for [`guard`].
        pub unsafe fn $fn<M: Model>(
            c: Fmi2Component,
            vr: *const Fmi2ValueReference,
            n: usize,
            value: *const $ty,
        ) -> Fmi2Status {
            // SAFETY: by the contract `vr` is NULL or holds `n` value references.
            let vrs = unsafe { slice_in(vr, n) };
            // SAFETY: by the contract `value` is NULL or holds `n` values.
            let values = unsafe { slice_in(value, n) };
            let body = |inst: &mut Instance<M>| {
                let (vrs, input) = arrays(n, vrs, values)?;
                #[allow(clippy::redundant_closure_call)]
                if ($fast)(inst, vrs, input)? {
                    return Ok(Fmi2Status::Ok);
                }
                let vars = M::variables();
                // First pass: check everything; second pass: store (nothing is stored if
                // any value is refused). The value reference indexes the table directly.
                for (&r, &raw) in vrs.iter().zip(input) {
                    let var = match vars.get(r as usize) {
                        Some(var @ Variable { access: Access::$vt { set: Some(_), .. }, .. }) => var,
                        found => return Err(unsettable(inst, r, VarType::$vt, found)),
                    };
                    inst.check_settable(var, r)?;
                    #[allow(clippy::redundant_closure_call)]
                    let v = ($conv)(raw);
                    #[allow(clippy::redundant_closure_call)]
                    if let Err(e) = ($check)(&v) {
                        return Err(bad_value(var.name, r, e));
                    }
                }
                for (&r, &raw) in vrs.iter().zip(input) {
                    // Checked above: every `r` is a settable variable of this type.
                    if let Some(Variable { access: Access::$vt { set: Some(set), .. }, .. }) =
                        vars.get(r as usize)
                    {
                        #[allow(clippy::redundant_closure_call)]
                        set(&mut inst.model, r, ($conv)(raw));
                    }
                }
                Ok(Fmi2Status::Ok)
            };
            // SAFETY: `c` is passed on under this function's own contract, which is `guard`'s.
            unsafe { guard::<M>(c, $name, lc::SET_VALUES, body) }
        }
    };
}

/// Why value reference `r` cannot be set as a `ty` (unknown, another type, not settable now,
/// or read-only), with the messages of the checks in their documented order.
#[cold]
#[inline(never)]
fn unsettable<M: Model>(
    inst: &Instance<M>,
    r: u32,
    ty: VarType,
    found: Option<&'static Variable<M>>,
) -> Failure {
    let var = match Instance::<M>::variable_of(r, ty, found) {
        Err(f) => return f,
        Ok(var) => var,
    };
    if let Err(f) = inst.check_settable(var, r) {
        return f;
    }
    Failure::Error(format!(
        "`{}` (value reference {r}) cannot be set",
        var.name
    ))
}

/// A getter's error for `name` (value reference `r`).
#[cold]
#[inline(never)]
fn value_error(name: &str, r: u32, e: &ModelError) -> Failure {
    Failure::Error(format!(
        "`{name}` (value reference {r}): {}",
        crate::error::message(e)
    ))
}

/// A refused value of `name` (value reference `r`).
#[cold]
#[inline(never)]
fn bad_value(name: &str, r: u32, e: String) -> Failure {
    Failure::Error(format!("`{name}` (value reference {r}): {e}"))
}

setter!(
    /// `fmi2SetReal`: NaN and infinite values are rejected with `fmi2Error`.
    set_real, "fmi2SetReal", f64, Real, |v: f64| v,
    |v: &f64| if v.is_finite() { Ok(()) } else { Err(format!("non-finite value {v} rejected")) },
    fast_set_real::<M>);
setter!(
    /// `fmi2SetInteger`.
    set_integer, "fmi2SetInteger", Fmi2Integer, Integer, |v: i32| v,
    |_: &i32| Ok::<(), String>(()), no_fast_set::<M, Fmi2Integer>);
setter!(
    /// `fmi2SetBoolean`.
    set_boolean, "fmi2SetBoolean", Fmi2Boolean, Boolean, |v: Fmi2Boolean| v != FMI2_FALSE,
    |_: &bool| Ok::<(), String>(()), no_fast_set::<M, Fmi2Boolean>);

/// `fmi2SetString`: the strings are copied.
///
/// # Safety
/// `vr` and `value` must point to `n` elements; `c` as for [`guard`].
pub unsafe fn set_string<M: Model>(
    c: Fmi2Component,
    vr: *const Fmi2ValueReference,
    n: usize,
    value: *const Fmi2String,
) -> Fmi2Status {
    // SAFETY: by the contract `vr` is NULL or holds `n` value references.
    let vrs = unsafe { slice_in(vr, n) };
    // SAFETY: by the contract `value` is NULL or holds `n` string pointers.
    let pointers = unsafe { slice_in(value, n) };
    // SAFETY: by the contract each pointer is NULL (refused below) or a NUL-terminated string;
    // the strings are copied here.
    let texts: Option<Vec<Option<String>>> =
        pointers.map(|ps| ps.iter().map(|&p| unsafe { opt_str(p) }).collect());
    let body = |inst: &mut Instance<M>| {
        let (vrs, texts) = arrays(n, vrs, texts)?;
        let mut setters = Vec::with_capacity(n);
        for (&r, text) in vrs.iter().zip(texts) {
            let var = Instance::<M>::variable(r, VarType::String)?;
            inst.check_settable(var, r)?;
            let Access::String { set: Some(set), .. } = &var.access else {
                return Err(Failure::Error(format!(
                    "`{}` (value reference {r}) cannot be set",
                    var.name
                )));
            };
            let v = text.ok_or_else(|| {
                Failure::Error(format!("`{}` (value reference {r}): NULL string", var.name))
            })?;
            setters.push((*set, r, v));
        }
        for (set, r, v) in setters {
            set(&mut inst.model, r, &v);
        }
        Ok(Fmi2Status::Ok)
    };
    // SAFETY: `c` is passed on under this function's own contract, which is `guard`'s.
    unsafe { guard::<M>(c, "fmi2SetString", lc::SET_VALUES, body) }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn placement_finds_runs_scattered_calls_and_calls_outside_the_block() {
        let block = (10, 5); // value references 10 ..= 14
        assert_eq!(placement(&[10, 11, 12, 13, 14], block), Placement::Run(0));
        assert_eq!(placement(&[12, 13], block), Placement::Run(2));
        assert_eq!(placement(&[14], block), Placement::Run(4));
        assert_eq!(placement(&[14, 10], block), Placement::Scattered);
        assert_eq!(placement(&[11, 11], block), Placement::Scattered);
        // A run that leaves the block, a reference before it, after it, none, no block.
        assert_eq!(placement(&[13, 14, 15], block), Placement::Outside);
        assert_eq!(placement(&[9, 10], block), Placement::Outside);
        assert_eq!(placement(&[10, 15], block), Placement::Outside);
        assert_eq!(placement(&[], block), Placement::Outside);
        assert_eq!(placement(&[0], (0, 0)), Placement::Outside);
        // Wrapping references near u32::MAX are not a run into the block.
        assert_eq!(placement(&[u32::MAX, 0], (0, 5)), Placement::Outside);
        assert_eq!(
            placement(&[u32::MAX - 1, u32::MAX], (u32::MAX - 1, 2)),
            Placement::Run(0)
        );
    }

    #[test]
    fn all_finite_refuses_nan_and_both_infinities_anywhere() {
        assert!(all_finite(&[]));
        assert!(all_finite(&[
            0.0,
            -0.0,
            1e308,
            -1e308,
            f64::MIN_POSITIVE,
            5e-324
        ]));
        for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
            for at in 0..7 {
                let mut v = [1.0; 7];
                v[at] = bad;
                assert!(!all_finite(&v), "{bad} at {at}");
            }
        }
    }
}
