//! The demo model (`fmi_glue::demo::Lag`) as a real FMU binary: this one macro call is all an
//! FMU crate adds to its model adapter and variable table.
//!
//! `cargo build --release -p fmi-glue --example lag_fmu --features demo` gives
//! `target/release/examples/liblag_fmu.so` (`cargo test -p fmi-glue` builds it in debug for the
//! C-boundary tests, which load it with `dlopen`).

fmi_glue::export_fmi2!(fmi_glue::demo::Lag);
fmi_glue::export_fmi3!(fmi_glue::demo::Lag);
// Frees the registry's emptied map when the library is unloaded (no caches of its own).
fmi_glue::release_at_unload!();
