//! FMI 3.0 (in progress).
