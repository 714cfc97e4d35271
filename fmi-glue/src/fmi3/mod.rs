//! FMI 3.0 (Co-Simulation and Model Exchange): C types, the life-cycle state machine as data,
//! and the generic implementations of every FMI 3.0 function ([`api`]), exported by
//! [`crate::export_fmi3!`].
//!
//! The same instance type, registry, dispatch, logging policy and model traits as FMI 2
//! ([`crate::fmi2`]); only the C signatures, the states and the masks differ. One cdylib may
//! invoke both `export_fmi2!` and `export_fmi3!` (the symbol names do not overlap), which is what
//! this project's FMU crates do: the same `.so` goes into the FMI 2 and the FMI 3 archive.

pub mod api;
mod functions;
pub mod state;
pub mod types;

pub use state::{Fmi3Function, ModelState, StateMask, EXPORTED_FUNCTIONS};

/// Export every FMI 3.0 function for a model type, as `#[unsafe(no_mangle)] extern "C"`
/// symbols of the crate that invokes it (once, in a cdylib).
///
/// ```ignore
/// fmi_glue::export_fmi3!(MyModel);                 // Co-Simulation only: ME functions fail
/// fmi_glue::export_fmi3!(MyModel, model_exchange); // also Model Exchange (M: ModelExchange)
/// ```
///
/// Functions of features the glue does not implement (Scheduled Execution, clocks, configuration
/// mode, per-element dependencies, output derivatives, value types the table does not use) are
/// exported too and return `fmi3Error` with a logged message (or, for getters/setters of unused
/// types called with no value references, `fmi3OK`).
#[macro_export]
macro_rules! export_fmi3 {
    ($model:ty) => {
        $crate::export_fmi3!(@impl $model, cs_only);
    };
    ($model:ty, model_exchange) => {
        $crate::export_fmi3!(@impl $model, model_exchange);
    };
    (@flag cs_only) => { false };
    (@flag model_exchange) => { true };
    (@impl $model:ty, $kind:ident) => {
        const _: () = assert!(
            <$model as $crate::CoSimModel>::INFO.model_exchange == $crate::export_fmi3!(@flag $kind),
            "ModelInfo::model_exchange must match the `model_exchange` argument of export_fmi3!"
        );

        #[doc(hidden)]
        type __Fmi3ExportedModel = $model;

        #[doc(hidden)]
        #[allow(non_snake_case, unused_variables, missing_docs, clippy::missing_safety_doc, clippy::too_many_arguments)]
        pub mod __fmi3_exports {
            use ::std::ffi::c_char;
            use $crate::fmi3::types::*;
            use $crate::fmi3::Fmi3Function as F;

            type Model = super::__Fmi3ExportedModel;

            mod glue {
                pub use $crate::fmi2::api::{guard_ptr, guard_unit};
                pub use $crate::fmi3::api::*;
                pub use $crate::fmi3::{guard_const_ptr, guard_status};
            }

            $crate::__fmi3_function_table!($crate::__fmi3_exports_from_table { $kind });
        }
    };
}

/// Run `f`, turning a panic into `fmi3Fatal` (last line of defence; the functions of [`api`]
/// already catch and log panics of model code).
#[inline(always)]
pub fn guard_status(f: impl FnOnce() -> types::fmi3Status) -> types::fmi3Status {
    std::panic::catch_unwind(std::panic::AssertUnwindSafe(f)).unwrap_or(types::fmi3Status::Fatal)
}

/// Run `f`, turning a panic into NULL.
#[inline(always)]
pub fn guard_const_ptr<T>(f: impl FnOnce() -> *const T) -> *const T {
    std::panic::catch_unwind(std::panic::AssertUnwindSafe(f)).unwrap_or(std::ptr::null())
}
