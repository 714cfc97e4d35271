//! The fmu-controller FMU (model adapter and variable table over `fmi-glue`).
