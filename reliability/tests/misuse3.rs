//! Targeted misuse of both units through FMI 3 (see `reliability::misuse3`): each case returns
//! the status the standard asks for and logs a message naming the problem; an FMI 3 closed loop
//! stepped between the cases is bit-identical to an undisturbed run.

use reliability::misuse3;

#[test]
fn fmi3_misuse_cases() {
    let r = misuse3::run();
    let failed: Vec<String> = r
        .cases
        .iter()
        .filter(|c| !c.pass)
        .map(|c| {
            format!(
                "{} / {} / {}: expected {}, got {}, needle {:?}, logged {:?}",
                c.unit, c.case, c.call, c.expected, c.got, c.needle, c.excerpt
            )
        })
        .collect();
    println!(
        "{} cases, bystander {} steps",
        r.cases.len(),
        r.bystander_steps
    );
    assert!(
        failed.is_empty(),
        "{} failed:\n{}",
        failed.len(),
        failed.join("\n")
    );
    assert!(r.cases.len() >= 60, "{}", r.cases.len());
    assert!(r.bystander_errors.is_empty(), "{:?}", r.bystander_errors);
    assert!(r.bystander_equal, "the bystander was disturbed");
}
