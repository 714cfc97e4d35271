//! The exported symbols of both FMI versions are written by these rules from each version's
//! function table (`fmi2/functions.rs`, `fmi3/functions.rs`): one rule per kind of body, so a
//! C function is declared once, in its table, and every export only forwards inside a panic
//! guard. The rules expand inside the hidden export module of [`crate::export_fmi2!`] /
//! [`crate::export_fmi3!`], where `glue` is the version's `api` module, `Model` the unit's model
//! type and `F` the version's function enum.

/// One exported symbol: `call` forwards every argument to `glue::$target`; `unit` does so for a
/// function without status; `const` returns a static string; `instance` creates an instance;
/// `refuse` logs `$why` and returns Error; `refuse_me` is FMI 2's refusal of a Model Exchange
/// function by a Co-Simulation-only unit.
#[doc(hidden)]
#[macro_export]
macro_rules! __fmi_export_one {
    (call $c:ident ($($p:ident : $t:ty),*) $ret:ty => $target:ident) => {
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn $c($($p: $t),*) -> $ret {
            // SAFETY: the export has the header's C signature of `$target`, so the master's
            // arguments carry exactly the contract `glue::$target` states (handles are looked up
            // in the registry, pointers checked before use).
            glue::guard_status(move || unsafe { glue::$target::<Model>($($p),*) })
        }
    };
    (unit $c:ident ($($p:ident : $t:ty),*) $ret:ty => $target:ident) => {
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn $c($($p: $t),*) {
            // SAFETY: as for `call`: the header's signature passes `glue::$target`'s contract on
            // unchanged (the handle is only a registry key).
            glue::guard_unit(move || unsafe { glue::$target::<Model>($($p),*) })
        }
    };
    (const $c:ident () $ret:ty => $target:ident) => {
        #[unsafe(no_mangle)]
        pub extern "C" fn $c() -> $ret {
            glue::guard_const_ptr(glue::$target)
        }
    };
    (instance $c:ident ($($p:ident : $t:ty),*) $ret:ty => $target:ident) => {
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn $c($($p: $t),*) -> $ret {
            // SAFETY: as for `call`: strings and callbacks arrive NULL or valid per the header,
            // which is `glue::$target`'s contract; it checks each for NULL before use.
            glue::guard_ptr(move || unsafe { glue::$target::<Model>($($p),*) })
        }
    };
    (refuse $c:ident ($p0:ident : $t0:ty $(, $p:ident : $t:ty)*) $ret:ty => $f:expr, $why:expr) => {
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn $c($p0: $t0 $(, $p: $t)*) -> $ret {
            // SAFETY: `unsupported` only looks the handle `$p0` up in the registry; the other
            // arguments are never touched.
            glue::guard_status(move || unsafe { glue::unsupported::<Model>($p0, $f, $why) })
        }
    };
    (refuse_me $c:ident ($p0:ident : $t0:ty $(, $p:ident : $t:ty)*) $ret:ty => $f:expr) => {
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn $c($p0: $t0 $(, $p: $t)*) -> $ret {
            // SAFETY: `model_exchange_unsupported` only looks the handle `$p0` up in the
            // registry; the other arguments are never touched.
            glue::guard_status(move || unsafe { glue::model_exchange_unsupported::<Model>($p0, $f) })
        }
    };
}
