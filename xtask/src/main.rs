//! Project tasks: `cargo xtask <task>`. See `cargo xtask help`.

fn main() {
    let task = std::env::args().nth(1).unwrap_or_default();
    match task.as_str() {
        "help" | "" => print_help(),
        other => {
            eprintln!("unknown task `{other}`");
            print_help();
            std::process::exit(2);
        }
    }
}

fn print_help() {
    println!("cargo xtask <task>\n\ntasks:\n  help    this text");
}
