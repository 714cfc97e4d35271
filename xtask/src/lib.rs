//! Project tasks as a library, so that the task modules can be unit-tested and reused; the
//! `cargo xtask` binary (`main.rs`) is a thin command-line front end.

pub mod fmu;
pub mod osp;
pub mod ssp;
