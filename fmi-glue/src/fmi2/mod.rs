//! FMI 2.0 Co-Simulation: C types, the life-cycle state machine, the instance registry and the
//! generic implementations of every FMI 2.0 function ([`api`]), exported by
//! [`crate::export_fmi2!`].

pub mod api;
mod functions;
pub mod state;
pub mod types;

pub use api::*;
pub use state::{Fmi2Function, ModelState, StateMask, EXPORTED_FUNCTIONS};

/// Export every FMI 2.0 function (common, Co-Simulation and Model Exchange) for a model type,
/// as `#[unsafe(no_mangle)] extern "C"` symbols of the crate that invokes it (once, in a cdylib).
///
/// ```ignore
/// fmi_glue::export_fmi2!(MyModel);                 // Co-Simulation only: ME functions fail
/// fmi_glue::export_fmi2!(MyModel, model_exchange); // also Model Exchange (M: ModelExchange)
/// ```
///
/// The functions live in a hidden module `__fmi2_exports`; each one only forwards to the
/// generic function of [`crate::fmi2::api`] inside a panic guard. The second form requires
/// `ModelInfo::model_exchange == true`, the first `false` (a compile-time check, so the XML and
/// the binary cannot disagree).
#[macro_export]
macro_rules! export_fmi2 {
    ($model:ty) => {
        $crate::export_fmi2!(@impl $model, cs_only);
    };
    ($model:ty, model_exchange) => {
        $crate::export_fmi2!(@impl $model, model_exchange);
    };
    (@flag cs_only) => { false };
    (@flag model_exchange) => { true };
    (@impl $model:ty, $kind:ident) => {
        const _: () = assert!(
            <$model as $crate::CoSimModel>::INFO.model_exchange == $crate::export_fmi2!(@flag $kind),
            "ModelInfo::model_exchange must match the `model_exchange` argument of export_fmi2!"
        );

        #[doc(hidden)]
        type __Fmi2ExportedModel = $model;

        #[doc(hidden)]
        #[allow(non_snake_case, unused_variables, missing_docs, clippy::missing_safety_doc)]
        pub mod __fmi2_exports {
            use ::std::ffi::{c_char, c_int};
            use $crate::fmi2::api as glue;
            use $crate::fmi2::types::*;
            use $crate::fmi2::Fmi2Function as F;

            type Model = super::__Fmi2ExportedModel;

            $crate::__fmi2_function_table!($crate::__fmi2_exports_from_table { $kind });
        }
    };
}
