//! The one list of control laws, [`for_each_law!`](crate::for_each_law), and the texts derived
//! from it ([`law_text!`](crate::law_text)). Everything that enumerates the laws expands this
//! table: the law modules ([`super`]), [`ControllerKind`](crate::ControllerKind) and the
//! per-sample dispatch ([`super::registry`]), the scenario's gain sections
//! ([`crate::scenario`]). Inside the crate the macros are used by textual scope (this module is
//! declared first, with `#[macro_use]`); other crates call them by path
//! (`amsim_controller::law_text!`).
//!
//! The table names each law's module and how to build it from a scenario (expanded by
//! [`super::registry`]), so no law module depends on the scenario (no module cycle).

/// Calls the macro `$callback!` with the list of laws, one entry each:
///
/// ```text
/// ($($extra)*)
/// name: Variant => LawType, "LABEL", "description", new(s) constructor [, gains GainsType];
/// ...
/// ```
///
/// `name` is the law's lower-case name: its CLI value, CSV file stem, module (`law/<name>.rs`)
/// and, with `gains`, its scenario section `[<name>]`. The first entry is the paper's law
/// ([`ControllerKind::PAPER`](crate::ControllerKind::PAPER)). `constructor` is an expression
/// building the law's [`Law`](super::Law) type from the scenario `s` (`&Scenario`): a law module
/// takes its gains and options as arguments and never sees the scenario, so this table is the
/// one place that knows which sections each law reads (GFTSM reads `[cngftsm]`, CNSM
/// `[cnsm]` and `[cngftsm]`). `$extra` are the tokens given after the callback, in a group.
#[macro_export]
macro_rules! for_each_law {
    ($($callback:ident)::+ $(, $extra:tt)*) => {
        $($callback)::+! {
            ($($extra)*)
            cngftsm: Cngftsm => $crate::law::cngftsm::Cngftsm, "CNGFTSM",
                "composite nonsingular global fast terminal sliding mode + ESO (the paper's law)",
                new(s) $crate::law::cngftsm::Cngftsm::new(&s.cngftsm, &s.options),
                gains $crate::law::cngftsm::CngftsmGains;
            gftsm: Gftsm => $crate::law::gftsm::Gftsm, "GFTSM",
                "nonsingular global fast terminal sliding mode without observer",
                new(s) $crate::law::gftsm::Gftsm::new(&s.cngftsm, &s.options);
            cnsm: Cnsm => $crate::law::cnsm::Cnsm, "CNSM",
                "composite nonsingular terminal sliding mode + ESO",
                new(s) $crate::law::cnsm::Cnsm::new(&s.cnsm, &s.cngftsm, &s.options),
                gains $crate::law::cnsm::CnsmGains;
            cpid: Cpid => $crate::law::cpid::Cpid, "CPID",
                "composite PID + ESO",
                new(s) $crate::law::cpid::Cpid::new(s.cpid),
                gains $crate::law::cpid::CpidGains;
            ibc: Ibc => $crate::law::ibc::Ibc, "IBC",
                "integral backstepping",
                new(s) $crate::law::ibc::Ibc::new(s.ibc),
                gains $crate::law::ibc::IbcGains;
        }
    };
}

/// A string literal listing the laws, for texts that must be constants (`concat!` works on it):
///
/// - `law_text!(names, ", ")`: every name, `"cngftsm, gftsm, …"`;
/// - `law_text!(labels, ", ")`: every label, `"CNGFTSM, GFTSM, …"`;
/// - `law_text!(paper_name)`, `law_text!(paper_label)`: the paper's law;
/// - `law_text!(other_names, ", ")`, `law_text!(other_labels, ", ")`: every law but the paper's.
#[macro_export]
macro_rules! law_text {
    ($what:ident) => {
        $crate::for_each_law!($crate::__law_text, $what, "")
    };
    ($what:ident, $sep:literal) => {
        $crate::for_each_law!($crate::__law_text, $what, $sep)
    };
}

/// The callback of [`law_text!`](crate::law_text) (not for direct use).
#[doc(hidden)]
#[macro_export]
macro_rules! __law_text {
    (($what:ident $sep:literal)
     $pname:ident : $PV:ident => $plaw:ty, $plabel:literal, $pdescr:literal,
       new($ps:ident) $pnew:expr $(, gains $PG:ty)?;
     $($name:ident : $V:ident => $law:ty, $label:literal, $descr:literal,
       new($s:ident) $new:expr $(, gains $G:ty)?;)*) => {
        $crate::__law_text!(@$what $sep; $pname $plabel; $($name $label;)*)
    };
    (@names $sep:literal; $pname:ident $plabel:literal; $($name:ident $label:literal;)*) => {
        concat!(stringify!($pname) $(, $sep, stringify!($name))*)
    };
    (@labels $sep:literal; $pname:ident $plabel:literal; $($name:ident $label:literal;)*) => {
        concat!($plabel $(, $sep, $label)*)
    };
    (@paper_name $sep:literal; $pname:ident $plabel:literal; $($name:ident $label:literal;)*) => {
        stringify!($pname)
    };
    (@paper_label $sep:literal; $pname:ident $plabel:literal; $($name:ident $label:literal;)*) => {
        $plabel
    };
    (@other_names $sep:literal; $pname:ident $plabel:literal;
     $first:ident $flabel:literal; $($name:ident $label:literal;)*) => {
        concat!(stringify!($first) $(, $sep, stringify!($name))*)
    };
    (@other_labels $sep:literal; $pname:ident $plabel:literal;
     $first:ident $flabel:literal; $($name:ident $label:literal;)*) => {
        concat!($flabel $(, $sep, $label)*)
    };
}
