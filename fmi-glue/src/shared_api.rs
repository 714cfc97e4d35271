//! The C entry points whose FMI 2.0 and FMI 3.0 forms differ only in their C types, names in
//! messages and enum variants: written once here and instantiated in `fmi2::api` and
//! `fmi3::api` (each version keeps its own `with_instance`, which the generated code calls).

/// Generates the dispatch wrappers `with_instance` / `with_instance_reading`, `c_bool`, and
/// `free_instance`, `set_debug_logging`, `exit_initialization_mode`, `terminate`,
/// `reset`, the six FMU-state functions, `enter_continuous_time_mode`,
/// `completed_integrator_step`, `set_time`, `set_continuous_states`, `get_continuous_states`
/// and `get_nominals_of_continuous_states` for one FMI version.
macro_rules! version_api {
    (
        prefix: $prefix:literal,
        component: $C:ty,
        status: $Status:ty,
        boolean: $Boolean:ty,
        true_: $True:expr,
        false_: $False:expr,
        real: $Real:ty,
        byte: $Byte:ty,
        fmu_state: $State:ty,
        state_word: $word:literal,
        function: $F:ident,
        state: $Lifecycle:ty,
        fmu_state_functions: [$Get:ident, $Set:ident, $Free:ident, $Size:ident, $Ser:ident, $De:ident],
        state_names: [$n_states:literal, $states:literal, $nominals:literal] $(,)?
    ) => {
        type Inst<M> = $crate::instance::Instance<M, $Lifecycle>;

        fn c_bool(b: bool) -> $Boolean {
            if b {
                $True
            } else {
                $False
            }
        }

        /// The single entry point for functions that take an instance (see
        /// `crate::instance::dispatch`): an invalid handle gives Error without logging.
        ///
        /// # Safety
        /// `c` may be anything; it is only dereferenced if it is a live handle of model `M`.
        unsafe fn with_instance<M: CoSimModel>(
            c: $C,
            f: $F,
            body: impl FnOnce(&mut Inst<M>) -> $crate::instance::Res,
        ) -> $Status {
            // SAFETY: `dispatch` only dereferences `c` once the registry knows it as a live
            // instance of `M` of this version; `body`'s pointers are its caller's contract.
            unsafe { $crate::instance::dispatch::<M, $F>(c as usize, f, |_| None, body) }
                .map(Into::into)
                .unwrap_or(<$Status>::Error)
        }

        /// [`with_instance`] for a getter: a refused call names the variables asked for.
        ///
        /// # Safety
        /// As [`with_instance`]; `vr` is only read as the body reads it.
        unsafe fn with_instance_reading<M: CoSimModel>(
            c: $C,
            f: $F,
            vr: *const $crate::variables::ValueReference,
            nvr: usize,
            body: impl FnOnce(&mut Inst<M>) -> $crate::instance::Res,
        ) -> $Status {
            // SAFETY: `vr` holds `nvr` value references (the getter's contract), checked by
            // `in_slice` inside `describe_vrs`.
            let subject = |inst: &Inst<M>| unsafe { inst.describe_vrs(vr, nvr) };
            // SAFETY: `dispatch` only dereferences `c` once the registry knows it as a live
            // instance of `M` of this version; `body`'s pointers are its caller's contract.
            unsafe { $crate::instance::dispatch::<M, $F>(c as usize, f, subject, body) }
                .map(Into::into)
                .unwrap_or(<$Status>::Error)
        }

        #[doc = concat!("`", $prefix, "FreeInstance`: accepted in every state; NULL, unknown or freed handles are ignored (the instance's FMU states are freed with it).")]
        ///
        /// # Safety
        /// `c` may be anything (it is only a registry key).
        pub unsafe fn free_instance<M: CoSimModel>(c: $C) {
            let _ = std::panic::catch_unwind(|| drop(Inst::<M>::unregister(c as usize)));
        }

        #[doc = concat!("`", $prefix, "SetDebugLogging`. No categories = all; `logAll` = all; unknown names are a warning.")]
        ///
        /// # Safety
        /// `categories` must point to `n` strings (NULL or NUL-terminated), or be anything for
        /// `n == 0`.
        pub unsafe fn set_debug_logging<M: CoSimModel>(
            c: $C,
            logging_on: $Boolean,
            n: usize,
            categories: *const *const std::ffi::c_char,
        ) -> $Status {
            // SAFETY: `c` is only dereferenced once the registry knows it as a live instance of
            // `M`; `categories` holds `n` strings, each NULL or NUL-terminated (contract), and
            // `c_strs` refuses a NULL array or string.
            unsafe {
                with_instance::<M>(c, $F::SetDebugLogging, move |inst| {
                    let names = $crate::core::c_strs(categories, n, "categories[]")?;
                    inst.set_debug_logging(
                        concat!($prefix, "SetDebugLogging"),
                        logging_on != $False,
                        &names,
                    )
                })
            }
        }

        #[doc = concat!("`", $prefix, "ExitInitializationMode`: Model Exchange goes to Event Mode, Co-Simulation to its stepping state.")]
        ///
        /// # Safety
        /// `c` may be anything.
        pub unsafe fn exit_initialization_mode<M: CoSimModel>(c: $C) -> $Status {
            // SAFETY: `c` is only dereferenced once the registry knows it as a live instance of
            // `M`; the body takes no pointers.
            unsafe {
                with_instance::<M>(c, $F::ExitInitializationMode, move |inst| {
                    inst.exit_initialization_mode()
                })
            }
        }

        #[doc = concat!("`", $prefix, "Terminate`.")]
        ///
        /// # Safety
        /// `c` may be anything.
        pub unsafe fn terminate<M: CoSimModel>(c: $C) -> $Status {
            // SAFETY: `c` is only dereferenced once the registry knows it as a live instance of
            // `M`; the body takes no pointers.
            unsafe { with_instance::<M>(c, $F::Terminate, move |inst| inst.terminate()) }
        }

        #[doc = concat!("`", $prefix, "Reset`: back to the state after instantiation (debug-logging settings and saved FMU states are kept).")]
        ///
        /// # Safety
        /// `c` may be anything.
        pub unsafe fn reset<M: CoSimModel>(c: $C) -> $Status {
            // SAFETY: `c` is only dereferenced once the registry knows it as a live instance of
            // `M`; the body takes no pointers.
            unsafe { with_instance::<M>(c, $F::Reset, move |inst| inst.reset()) }
        }

        #[doc = concat!("`", $prefix, "Get", $word, "`: saves a copy of the instance (model, time, life-cycle state).")]
        ///
        /// # Safety
        /// `state` must be NULL or point to an FMU state handle.
        pub unsafe fn get_fmu_state<M: CoSimModel>(c: $C, state: *mut $State) -> $Status {
            // SAFETY: `c` is only dereferenced once the registry knows it as a live instance of
            // `M`; `state` is NULL (refused) or points to a handle (contract); the handle itself is
            // only a key into the instance's saved states.
            unsafe { with_instance::<M>(c, $F::$Get, move |inst| inst.get_fmu_state(state, $word)) }
        }

        #[doc = concat!("`", $prefix, "Set", $word, "`: restores a saved state (including its life-cycle state).")]
        ///
        /// # Safety
        /// `c` and `state` may be anything (`state` is only a key).
        pub unsafe fn set_fmu_state<M: CoSimModel>(c: $C, state: $State) -> $Status {
            // SAFETY: `c` is only dereferenced once the registry knows it as a live instance of
            // `M`; `state` is only a key into the instance's saved states, never dereferenced.
            unsafe { with_instance::<M>(c, $F::$Set, move |inst| inst.set_fmu_state(state)) }
        }

        #[doc = concat!("`", $prefix, "Free", $word, "`: frees `*state` and sets it to NULL (`*state == NULL` is a no-op).")]
        ///
        /// # Safety
        /// `state` must be NULL or point to an FMU state handle.
        pub unsafe fn free_fmu_state<M: CoSimModel>(c: $C, state: *mut $State) -> $Status {
            // SAFETY: `c` is only dereferenced once the registry knows it as a live instance of
            // `M`; `state` is NULL (refused) or points to a handle (contract); the handle itself is
            // only a key into the instance's saved states.
            unsafe { with_instance::<M>(c, $F::$Free, move |inst| inst.free_fmu_state(state, $word)) }
        }

        #[doc = concat!("`", $prefix, "Serialized", $word, "Size`.")]
        ///
        /// # Safety
        /// `size` must be NULL or point to a `size_t`.
        pub unsafe fn serialized_fmu_state_size<M: CoSimModel>(
            c: $C,
            state: $State,
            size: *mut usize,
        ) -> $Status {
            // SAFETY: `c` is only dereferenced once the registry knows it as a live instance of
            // `M`; `state` is only a key into the saved states, and `size` is NULL (refused) or
            // points to a `size_t` (contract).
            unsafe {
                with_instance::<M>(c, $F::$Size, move |inst| {
                    inst.serialized_fmu_state_size(state, size)
                })
            }
        }

        #[doc = concat!("`", $prefix, "Serialize", $word, "`: `size` must be at least what the size function reported.")]
        ///
        /// # Safety
        /// `bytes` must point to `size` writable bytes.
        pub unsafe fn serialize_fmu_state<M: CoSimModel>(
            c: $C,
            state: $State,
            bytes: *mut $Byte,
            size: usize,
        ) -> $Status {
            // SAFETY: `c` is only dereferenced once the registry knows it as a live instance of
            // `M`; `state` is only a key into the saved states, and `bytes` holds `size` writable
            // bytes (contract), checked non-NULL before use.
            unsafe {
                with_instance::<M>(c, $F::$Ser, move |inst| {
                    inst.serialize_fmu_state(state, bytes.cast::<u8>(), size)
                })
            }
        }

        #[doc = concat!("`", $prefix, "Deserialize", $word, "`: creates (`*state == NULL`) or overwrites an FMU state of this instance from bytes serialized by the same FMU, FMI version and interface (token checked).")]
        ///
        /// # Safety
        /// `bytes` must point to `size` readable bytes; `state` to an FMU state handle.
        pub unsafe fn deserialize_fmu_state<M: CoSimModel>(
            c: $C,
            bytes: *const $Byte,
            size: usize,
            state: *mut $State,
        ) -> $Status {
            // SAFETY: `c` is only dereferenced once the registry knows it as a live instance of
            // `M`; `bytes` holds `size` readable bytes and `state` points to a handle (contract),
            // both checked non-NULL before use.
            unsafe {
                with_instance::<M>(c, $F::$De, move |inst| {
                    inst.deserialize_fmu_state(bytes.cast::<u8>(), size, state, $word)
                })
            }
        }

        #[doc = concat!("`", $prefix, "EnterContinuousTimeMode`.")]
        ///
        /// # Safety
        /// `c` may be anything.
        pub unsafe fn enter_continuous_time_mode<M: ModelExchange>(c: $C) -> $Status {
            // SAFETY: `c` is only dereferenced once the registry knows it as a live instance of
            // `M`; the body takes no pointers.
            unsafe {
                with_instance::<M>(c, $F::EnterContinuousTimeMode, move |inst| {
                    inst.enter_continuous_time_mode()
                })
            }
        }

        #[doc = concat!("`", $prefix, "CompletedIntegratorStep`: never asks for an event or termination.")]
        ///
        /// # Safety
        /// The out pointers must be NULL or valid for writes.
        pub unsafe fn completed_integrator_step<M: ModelExchange>(
            c: $C,
            _no_set_fmu_state_prior_to_current_point: $Boolean,
            enter_event_mode: *mut $Boolean,
            terminate_simulation: *mut $Boolean,
        ) -> $Status {
            // SAFETY: `c` is only dereferenced once the registry knows it as a live instance of
            // `M`; each out pointer is NULL (refused by `out_ref`) or valid for writes (contract).
            unsafe {
                with_instance::<M>(c, $F::CompletedIntegratorStep, |_| {
                    *$crate::core::out_ref(enter_event_mode, "enterEventMode")? = $False;
                    *$crate::core::out_ref(terminate_simulation, "terminateSimulation")? = $False;
                    Ok(Status::Ok)
                })
            }
        }

        #[doc = concat!("`", $prefix, "SetTime`: must be finite.")]
        ///
        /// # Safety
        /// `c` may be anything.
        pub unsafe fn set_time<M: ModelExchange>(c: $C, time: $Real) -> $Status {
            // SAFETY: `c` is only dereferenced once the registry knows it as a live instance of
            // `M`; the other argument is a plain number.
            unsafe { with_instance::<M>(c, $F::SetTime, move |inst| inst.set_time(time)) }
        }

        #[doc = concat!("`", $prefix, "SetContinuousStates`: `", $n_states, "` must be the number of states.")]
        ///
        /// # Safety
        /// `x` must point to `nx` values.
        pub unsafe fn set_continuous_states<M: ModelExchange>(
            c: $C,
            x: *const $Real,
            nx: usize,
        ) -> $Status {
            // SAFETY: `c` is only dereferenced once the registry knows it as a live instance of
            // `M`; `x` holds `nx` values (contract), and `nx` is checked against the model's states
            // and `x` against NULL before reading.
            unsafe {
                with_instance::<M>(c, $F::SetContinuousStates, move |inst| {
                    inst.set_continuous_states(x, nx, $n_states, $states)
                })
            }
        }

        #[doc = concat!("`", $prefix, "GetContinuousStates`.")]
        ///
        /// # Safety
        /// `x` must point to `nx` writable values.
        pub unsafe fn get_continuous_states<M: ModelExchange>(
            c: $C,
            x: *mut $Real,
            nx: usize,
        ) -> $Status {
            // SAFETY: `c` is only dereferenced once the registry knows it as a live instance of
            // `M`; `x` holds `nx` writable values (contract), and `nx` is checked against the
            // model's states and `x` against NULL before writing.
            unsafe {
                with_instance::<M>(c, $F::GetContinuousStates, move |inst| {
                    inst.continuous_states(x, nx, $n_states, $states)
                })
            }
        }

        #[doc = concat!("`", $prefix, "GetNominalsOfContinuousStates`.")]
        ///
        /// # Safety
        /// `nominals` must point to `nx` writable values.
        pub unsafe fn get_nominals_of_continuous_states<M: ModelExchange>(
            c: $C,
            nominals: *mut $Real,
            nx: usize,
        ) -> $Status {
            // SAFETY: `c` is only dereferenced once the registry knows it as a live instance of
            // `M`; `nominals` holds `nx` writable values (contract), and `nx` is checked against
            // the model's states and the pointer against NULL before writing.
            unsafe {
                with_instance::<M>(c, $F::GetNominalsOfContinuousStates, move |inst| {
                    inst.nominals(nominals, nx, $n_states, $nominals)
                })
            }
        }
    };
}

pub(crate) use version_api;
