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
    ($(#[$doc:meta])* $fn:ident, $name:literal, $ty:ty, $vt:ident, $conv:expr) => {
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
    /// `fmi2GetReal`.
    get_real, "fmi2GetReal", f64, Real, |v: f64| v);
getter!(
    /// `fmi2GetInteger`.
    get_integer, "fmi2GetInteger", Fmi2Integer, Integer, |v: i32| v);
getter!(
    /// `fmi2GetBoolean`.
    get_boolean, "fmi2GetBoolean", Fmi2Boolean, Boolean, |v: bool| v as Fmi2Boolean);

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
    ($(#[$doc:meta])* $fn:ident, $name:literal, $ty:ty, $vt:ident, $conv:expr, $check:expr) => {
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
    |v: &f64| if v.is_finite() { Ok(()) } else { Err(format!("non-finite value {v} rejected")) });
setter!(
    /// `fmi2SetInteger`.
    set_integer, "fmi2SetInteger", Fmi2Integer, Integer, |v: i32| v,
    |_: &i32| Ok::<(), String>(()));
setter!(
    /// `fmi2SetBoolean`.
    set_boolean, "fmi2SetBoolean", Fmi2Boolean, Boolean, |v: Fmi2Boolean| v != FMI2_FALSE,
    |_: &bool| Ok::<(), String>(()));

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
