//! `reliability`: the long runs and the report behind `cargo xtask reliability`.
fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    match args.first().map(String::as_str) {
        Some("misuse") => {
            let r = reliability::misuse::run();
            print!("{}", reliability::report::cases_table(&r.cases));
            print!("{}", reliability::report::matrix_table(&r.matrix));
        }
        _ => eprintln!("usage: reliability misuse"),
    }
}
