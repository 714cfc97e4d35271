//! Generic FMI layer shared by the plant and controller units (see ARCHITECTURE.md).
