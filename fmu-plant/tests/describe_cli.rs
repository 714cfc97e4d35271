//! The describe binary's command line (`cmdline::testing::assert_describe_command_line`:
//! `--help` prints the usage and writes nothing, an unknown flag is a usage error, exit 2).

#[test]
fn help_writes_nothing_and_a_bad_flag_exits_2() {
    let exe = env!("CARGO_BIN_EXE_auv_plant-describe");
    cmdline::testing::assert_describe_command_line(exe, env!("CARGO_MANIFEST_DIR"));
}
