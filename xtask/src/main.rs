//! Project tasks: `cargo xtask <task>`. See `cargo xtask help`.

use std::path::Path;

use xtask::fmu;

fn main() {
    let mut args = std::env::args().skip(1);
    let task = args.next().unwrap_or_default();
    let rest: Vec<String> = args.collect();
    let result = match task.as_str() {
        "help" | "" => {
            print_help();
            Ok(())
        }
        "fmu-check" => fmu_check(&rest),
        "fmu-demo" => fmu::fmu_demo().map(|p| println!("wrote {}", p.display())),
        other => {
            eprintln!("unknown task `{other}`");
            print_help();
            std::process::exit(2);
        }
    };
    if let Err(e) = result {
        eprintln!("error: {e}");
        std::process::exit(1);
    }
}

/// `cargo xtask fmu-check FILE.fmu...`: archive layout, modelDescription.xml, exported symbols.
fn fmu_check(paths: &[String]) -> Result<(), String> {
    if paths.is_empty() {
        return Err("usage: cargo xtask fmu-check FILE.fmu...".into());
    }
    for p in paths {
        let r = fmu::check_fmu(Path::new(p), true)?;
        println!(
            "{p}: ok ({}, guid {}, {} entries)",
            r.model_identifier,
            r.guid,
            r.entries.len()
        );
    }
    Ok(())
}

fn print_help() {
    println!(
        "cargo xtask <task>\n\ntasks:\n  help                  this text\n  \
         fmu-check FILE.fmu... check archive layout, modelDescription.xml and that the binary \
         exports every FMI 2.0 function\n  \
         fmu-demo              build fmi-glue's demo model as a cdylib and package it as \
         target/fmu/lag.fmu"
    );
}
