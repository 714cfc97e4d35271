//! Prints `modelDescription.xml` (or `--html`: the documentation page) of `auv_sensors`; used by
//! `cargo xtask fmu`.
fn main() -> std::process::ExitCode {
    fmi_glue::xml::describe_main::<fmu_sensors::SensorUnit>()
}
