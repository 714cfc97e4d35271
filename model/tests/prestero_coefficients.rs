//! The added-mass cross terms derived from `C_A` (Fossen's construction on `M_A`) against the
//! values Prestero (2001) prints for REMUS 100.

use model::reference::prestero_cross_terms_from_added_mass;
use model::VehicleParams;

/// Prestero's printed added-mass cross terms (his Table of added-mass cross terms).
///
/// `Y_ura`, `Z_uqa`, `M_uqa` and `N_ura` are listed by Prestero as `X_u̇`, `−X_u̇`, `−Z_q̇` and
/// `Y_ṙ`; the numbers below are those formulas evaluated with his added masses (−0.930, 1.93), and
/// they are consistent with his combined coefficients (e.g. `Z_uq = Z_uqa + Z_uqf = 0.93 − 6.15
/// = −5.22`, `Y_ur = −0.93 + 6.15 = 5.22`).
const PRINTED: &[(&str, f64)] = &[
    ("X_wq", -35.5),
    ("X_qq", -1.93),
    ("X_vr", 35.5),
    ("X_rr", -1.93),
    ("Y_wp", 35.5),
    ("Y_pq", 1.93),
    ("Y_ura", -0.930),
    ("Z_vp", -35.5),
    ("Z_rp", 1.93),
    ("Z_uqa", 0.930),
    ("M_uwa", 34.6),
    ("M_uqa", 1.93),
    ("M_vp", -1.93),
    ("N_uva", -34.6),
    ("N_ura", 1.93),
    ("N_wp", -1.93),
];

fn derived(p: &VehicleParams, name: &str) -> f64 {
    prestero_cross_terms_from_added_mass(p)
        .into_iter()
        .find(|(n, _)| *n == name)
        .unwrap_or_else(|| panic!("no derived coefficient {name}"))
        .1
}

fn within_one_percent(derived: f64, printed: f64) -> bool {
    (derived - printed).abs() <= 0.01 * printed.abs()
}

#[test]
fn derived_cross_terms_match_prestero_table() {
    let p = VehicleParams::remus100();
    for &(name, printed) in PRINTED {
        let d = derived(&p, name);
        assert!(
            within_one_percent(d, printed),
            "{name}: derived {d}, Prestero prints {printed}"
        );
    }
}

#[test]
fn every_derived_term_is_listed_once() {
    let p = VehicleParams::remus100();
    let terms = prestero_cross_terms_from_added_mass(&p);
    for (i, (a, _)) in terms.iter().enumerate() {
        assert!(terms[i + 1..].iter().all(|(b, _)| a != b), "{a} twice");
    }
    for &(name, _) in PRINTED {
        assert!(terms.iter().any(|(n, _)| *n == name), "{name} missing");
    }
    for name in ["M_rp", "N_pq", "K_vw", "K_rw", "K_qv", "K_qr"] {
        assert!(terms.iter().any(|(n, _)| *n == name), "{name} missing");
    }
}

/// `M_rp = K_ṗ − N_ṙ` and `N_pq = M_q̇ − K_ṗ` depend on the roll added inertia, which the preset
/// carries in Prestero's adjusted value (−0.0704 = 5 × −0.0141). His printed 4.86 / −4.86 fit the
/// unadjusted value only.
#[test]
fn roll_added_inertia_terms_match_prestero_only_unadjusted() {
    let adjusted = VehicleParams::remus100();
    assert_eq!(adjusted.K_pdot, -0.0704);
    let m_rp = derived(&adjusted, "M_rp");
    let n_pq = derived(&adjusted, "N_pq");
    assert!(
        (m_rp - 4.81).abs() < 0.005,
        "M_rp = {m_rp} with adjusted K_pdot"
    );
    assert!(
        (n_pq + 4.81).abs() < 0.005,
        "N_pq = {n_pq} with adjusted K_pdot"
    );
    assert!(!within_one_percent(m_rp, 4.86), "M_rp = {m_rp}");
    assert!(!within_one_percent(n_pq, -4.86), "N_pq = {n_pq}");

    let mut unadjusted = adjusted;
    unadjusted.K_pdot = -0.0141;
    let m_rp = derived(&unadjusted, "M_rp");
    let n_pq = derived(&unadjusted, "N_pq");
    assert!(
        within_one_percent(m_rp, 4.86),
        "M_rp = {m_rp} with K_pdot = -0.0141"
    );
    assert!(
        within_one_percent(n_pq, -4.86),
        "N_pq = {n_pq} with K_pdot = -0.0141"
    );
}

/// The roll cross terms that Prestero omits vanish for REMUS (axisymmetric added mass), and do
/// not in general.
#[test]
fn roll_cross_terms_vanish_for_remus_only() {
    let p = VehicleParams::remus100();
    for name in ["K_vw", "K_rw", "K_qv", "K_qr"] {
        assert_eq!(derived(&p, name), 0.0, "{name}");
    }
    let mut q = p;
    q.Y_vdot = -30.0;
    q.Y_rdot = 2.5;
    q.N_vdot = 2.5;
    q.M_qdot = -5.5;
    assert!((derived(&q, "K_vw") - (-35.5 + 30.0)).abs() < 1e-12);
    assert!((derived(&q, "K_rw") - (-2.5 + 1.93)).abs() < 1e-12);
    assert!((derived(&q, "K_qv") - (-1.93 + 2.5)).abs() < 1e-12);
    assert!((derived(&q, "K_qr") - (-4.88 + 5.5)).abs() < 1e-12);
}

/// Prestero's combined lift coefficients split into the added-mass part (from `C_A`) and the
/// remainder that the model puts in `D`; for REMUS the remainders are his fin and body lift terms.
#[test]
fn combined_lift_coefficients_split_into_added_mass_and_lift() {
    let p = VehicleParams::remus100();
    // Y_ur = Y_ura + Y_urf, Y_urf = 6.15; Z_uq = Z_uqa + Z_uqf, Z_uqf = −6.15.
    assert!((p.Y_ur - derived(&p, "Y_ura") - 6.15).abs() < 1e-9);
    assert!((p.Z_uq - derived(&p, "Z_uqa") + 6.15).abs() < 1e-9);
    // M_uq = M_uqa + M_uqf, N_ur = N_ura + N_urf with |fin part| = 3.93.
    assert!((p.M_uq - derived(&p, "M_uqa") + 3.93).abs() < 1e-9);
    assert!((p.N_ur - derived(&p, "N_ura") + 3.93).abs() < 1e-9);
    // The Munk moment is larger than the combined M_uw: body + fin lift is −10.57.
    assert!((p.M_uw - derived(&p, "M_uwa") + 10.57).abs() < 1e-9);
    assert!((p.N_uv - derived(&p, "N_uva") - 10.57).abs() < 1e-9);
}
