//! Prints the open-loop report of the REMUS 100 preset: `cargo run -p model --example open_loop`.
fn main() {
    match model::open_loop::report(&model::VehicleParams::remus100()) {
        Ok(text) => print!("{text}"),
        Err(e) => {
            eprintln!("open-loop report failed: {e}");
            std::process::exit(1);
        }
    }
}
