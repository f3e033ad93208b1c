//! `fmi2Get*` / `fmi2Set*`: value references checked against the variable table (existence,
//! type, causality, life-cycle state, finiteness) before anything is stored.

use super::{guard, opt_str};
use crate::instance::{Failure, Instance};
use crate::lifecycle as lc;
use crate::model::Model;
use crate::types::*;
use crate::variable::{Access, VarType, Variable};
use std::ffi::CString;

/// Check the array arguments of a get/set call and return them as slices.
///
/// # Safety
/// Non-NULL pointers must point to `n` elements.
unsafe fn arrays<'a, T>(
    vr: *const Fmi2ValueReference,
    n: usize,
    values: *const T,
) -> Result<(&'a [Fmi2ValueReference], *const T), Failure> {
    if n == 0 {
        return Ok((&[], values));
    }
    if vr.is_null() || values.is_null() {
        return Err(Failure::Error(format!(
            "NULL value-reference or value array for {n} values"
        )));
    }
    // SAFETY: see the contract.
    Ok((unsafe { std::slice::from_raw_parts(vr, n) }, values))
}

macro_rules! getter {
    ($(#[$doc:meta])* $fn:ident, $name:literal, $ty:ty, $vt:ident, $conv:expr, $fast:expr) => {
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
            // SAFETY: forwarded contract.
            unsafe {
                guard::<M>(c, $name, lc::GET_VALUES, |inst| {
                    let (vrs, out) = arrays(vr, n, value as *const $ty)?;
                    let out = out as *mut $ty;
                    #[allow(clippy::redundant_closure_call)]
                    if ($fast)(inst, vrs, out)? {
                        return Ok(Fmi2Status::Ok);
                    }
                    for (i, &r) in vrs.iter().enumerate() {
                        let var = Instance::<M>::variable(r, VarType::$vt)?;
                        let Access::$vt { get, .. } = &var.access else {
                            unreachable!("type checked by variable()")
                        };
                        let v = get(&mut inst.model, r).map_err(|e| {
                            Failure::Error(format!("`{}` (value reference {r}): {e}", var.name))
                        })?;
                        #[allow(clippy::redundant_closure_call)]
                        out.add(i).write(($conv)(v));
                    }
                    Ok(Fmi2Status::Ok)
                })
            }
        }
    };
}

getter!(
    /// `fmi2GetReal` (with the direct path of [`Model::REAL_OUTPUT_BLOCK`]).
    get_real, "fmi2GetReal", f64, Real, |v: f64| v, fast_get_real::<M>);
getter!(
    /// `fmi2GetInteger`.
    get_integer, "fmi2GetInteger", Fmi2Integer, Integer, |v: i32| v, no_fast_path::<M, Fmi2Integer>);
getter!(
    /// `fmi2GetBoolean`.
    get_boolean, "fmi2GetBoolean", Fmi2Boolean, Boolean, |v: bool| v as Fmi2Boolean,
    no_fast_path::<M, Fmi2Boolean>);

/// Whether every reference of `vrs` lies in the block `(first, count)`.
#[inline]
fn in_block(vrs: &[Fmi2ValueReference], (first, count): (u32, u32)) -> bool {
    count > 0 && vrs.iter().all(|&r| r.wrapping_sub(first) < count)
}

/// The types without a direct path.
#[inline]
fn no_fast_path<M: Model, T>(
    _: &mut Instance<M>,
    _: &[Fmi2ValueReference],
    _: *mut T,
) -> Result<bool, Failure> {
    Ok(false)
}

/// `fmi2GetReal` of references that all lie in [`Model::REAL_OUTPUT_BLOCK`]: read them from
/// [`Model::real_output_values`] (`Ok(false)`: not served here, use the variable table).
///
/// # Safety
/// `out` must point to `vrs.len()` elements.
#[inline]
unsafe fn fast_get_real<M: Model>(
    inst: &mut Instance<M>,
    vrs: &[Fmi2ValueReference],
    out: *mut f64,
) -> Result<bool, Failure> {
    let block = M::REAL_OUTPUT_BLOCK;
    if !in_block(vrs, block) {
        return Ok(false);
    }
    let values = match inst.model.real_output_values() {
        Ok(v) if v.len() == block.1 as usize => v,
        Ok(_) => return Ok(false),
        Err(e) => {
            let r = vrs[0];
            let name = M::variables().get(r as usize).map_or("?", |v| v.name);
            return Err(Failure::Error(format!(
                "`{name}` (value reference {r}): {e}"
            )));
        }
    };
    for (i, &r) in vrs.iter().enumerate() {
        // SAFETY: `i < vrs.len()`, see the contract; `r − first < count` was checked.
        unsafe { out.add(i).write(values[(r - block.0) as usize]) };
    }
    Ok(true)
}

/// `fmi2SetReal` of references that all lie in [`Model::REAL_INPUT_BLOCK`]: refuse the call if
/// any value is not finite (storing none), else store them in [`Model::real_input_slots`]
/// (`Ok(false)`: not served here, use the variable table).
///
/// # Safety
/// `input` must point to `vrs.len()` elements.
#[inline]
unsafe fn fast_set_real<M: Model>(
    inst: &mut Instance<M>,
    vrs: &[Fmi2ValueReference],
    input: *const f64,
) -> Result<bool, Failure> {
    let (first, count) = M::REAL_INPUT_BLOCK;
    if count == 0 || vrs.is_empty() {
        return Ok(false);
    }
    // SAFETY: see the contract.
    let values = unsafe { std::slice::from_raw_parts(input, vrs.len()) };
    // One branch-free pass over the call (it vectorises): all in the block, all finite.
    let mut in_block = true;
    let mut finite = true;
    for (&r, v) in vrs.iter().zip(values) {
        in_block &= r.wrapping_sub(first) < count;
        finite &= v.is_finite();
    }
    if !in_block {
        return Ok(false);
    }
    if !finite {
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
    for (&r, &v) in vrs.iter().zip(values) {
        slots[(r - first) as usize] = v;
    }
    inst.model.real_inputs_stored();
    Ok(true)
}

/// The types without a direct path (setters).
#[inline]
fn no_fast_set<M: Model, T>(
    _: &mut Instance<M>,
    _: &[Fmi2ValueReference],
    _: *const T,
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
    // SAFETY: forwarded contract.
    unsafe {
        guard::<M>(c, "fmi2GetString", lc::GET_VALUES, |inst| {
            let (vrs, out) = arrays(vr, n, value as *const Fmi2String)?;
            let out = out as *mut Fmi2String;
            let mut strings = Vec::with_capacity(n);
            for &r in vrs {
                let var = Instance::<M>::variable(r, VarType::String)?;
                let Access::String { get, .. } = &var.access else {
                    unreachable!("type checked by variable()")
                };
                let v = get(&mut inst.model, r).map_err(|e| {
                    Failure::Error(format!("`{}` (value reference {r}): {e}", var.name))
                })?;
                strings.push(CString::new(v.replace('\0', "")).unwrap_or_default());
            }
            inst.strings = strings;
            for (i, s) in inst.strings.iter().enumerate() {
                out.add(i).write(s.as_ptr());
            }
            Ok(Fmi2Status::Ok)
        })
    }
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
            // SAFETY: forwarded contract.
            unsafe {
                guard::<M>(c, $name, lc::SET_VALUES, |inst| {
                    let (vrs, input) = arrays(vr, n, value)?;
                    #[allow(clippy::redundant_closure_call)]
                    if ($fast)(inst, vrs, input)? {
                        return Ok(Fmi2Status::Ok);
                    }
                    let vars = M::variables();
                    // First pass: check everything; second pass: store (nothing is stored if
                    // any value is refused). The value reference indexes the table directly.
                    for (i, &r) in vrs.iter().enumerate() {
                        let var = match vars.get(r as usize) {
                            Some(var @ Variable { access: Access::$vt { set: Some(_), .. }, .. }) => var,
                            found => return Err(unsettable(inst, r, VarType::$vt, found)),
                        };
                        inst.check_settable(var, r)?;
                        #[allow(clippy::redundant_closure_call)]
                        let v = ($conv)(input.add(i).read());
                        #[allow(clippy::redundant_closure_call)]
                        if let Err(e) = ($check)(&v) {
                            return Err(bad_value(var.name, r, e));
                        }
                    }
                    for (i, &r) in vrs.iter().enumerate() {
                        // Checked above: every `r` is a settable variable of this type.
                        if let Some(Variable { access: Access::$vt { set: Some(set), .. }, .. }) =
                            vars.get(r as usize)
                        {
                            #[allow(clippy::redundant_closure_call)]
                            set(&mut inst.model, r, ($conv)(input.add(i).read()));
                        }
                    }
                    Ok(Fmi2Status::Ok)
                })
            }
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
    // SAFETY: forwarded contract.
    unsafe {
        guard::<M>(c, "fmi2SetString", lc::SET_VALUES, |inst| {
            let (vrs, input) = arrays(vr, n, value)?;
            let mut setters = Vec::with_capacity(n);
            for (i, &r) in vrs.iter().enumerate() {
                let var = Instance::<M>::variable(r, VarType::String)?;
                inst.check_settable(var, r)?;
                let Access::String { set: Some(set), .. } = &var.access else {
                    return Err(Failure::Error(format!(
                        "`{}` (value reference {r}) cannot be set",
                        var.name
                    )));
                };
                let v = opt_str(input.add(i).read()).ok_or_else(|| {
                    Failure::Error(format!("`{}` (value reference {r}): NULL string", var.name))
                })?;
                setters.push((*set, r, v));
            }
            for (set, r, v) in setters {
                set(&mut inst.model, r, &v);
            }
            Ok(Fmi2Status::Ok)
        })
    }
}
