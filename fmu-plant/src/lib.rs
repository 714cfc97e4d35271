//! The fmu-plant FMU (model adapter and variable table over `fmi-glue`).
