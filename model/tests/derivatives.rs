//! The derivatives the generator emits (forward sweeps through hubs for the Jacobian, one
//! forward sweep for `J v`, one reverse sweep for `wᵀ J`) against the per-entry symbolic
//! Jacobian of the same equations, evaluated by codegen's numeric evaluator, and against each
//! other, on random states and on REMUS and perturbed asymmetric vehicles.

use codegen::{evaluate, Mode, Sym, SymMatrix};
use model::{PhysicsError, Vehicle, VehicleParams};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

#[path = "../build/physics.rs"]
#[allow(dead_code)]
mod physics;

include!("../src/vehicle/table.rs");

macro_rules! parameter_names {
    ($($field:ident, $unit:literal, $doc:literal;)*) => {
        const PARAMETER_NAMES: &[&str] = &[$(stringify!($field),)*];
    };
}
vehicle_parameter_table!(parameter_names);

fn random_state(rng: &mut ChaCha8Rng) -> [f64; 12] {
    let mut x = [0.0; 12];
    for v in &mut x[..3] {
        *v = rng.gen_range(-50.0..50.0);
    }
    x[3] = rng.gen_range(-3.1..3.1);
    x[4] = rng.gen_range(-1.4..1.4);
    x[5] = rng.gen_range(-3.1..3.1);
    x[6] = rng.gen_range(-0.5..2.5);
    for v in &mut x[7..9] {
        *v = rng.gen_range(-0.6..0.6);
    }
    for v in &mut x[9..] {
        *v = rng.gen_range(-1.0..1.0);
    }
    x
}

fn random_input(rng: &mut ChaCha8Rng) -> ([f64; 3], [f64; 3]) {
    (
        [
            rng.gen_range(-5.0..20.0),
            rng.gen_range(-0.3..0.3),
            rng.gen_range(-0.3..0.3),
        ],
        [
            rng.gen_range(-0.5..0.5),
            rng.gen_range(-0.5..0.5),
            rng.gen_range(-0.1..0.1),
        ],
    )
}

/// REMUS (even cases) or REMUS with every coefficient perturbed and the parameters the
/// symmetric specialisation assumes zero made non-zero (odd cases); always valid.
fn vehicle(rng: &mut ChaCha8Rng, case: usize) -> VehicleParams {
    let base = VehicleParams::remus100();
    if case.is_multiple_of(2) {
        return base;
    }
    loop {
        let mut a = base.to_array();
        for v in a.iter_mut() {
            *v *= rng.gen_range(0.7..1.3);
        }
        let mut p = VehicleParams::from_array(&a);
        p.y_g = rng.gen_range(-0.01..0.01);
        p.x_b = rng.gen_range(-0.02..0.02);
        p.y_b = rng.gen_range(-0.01..0.01);
        p.z_b = rng.gen_range(-0.01..0.01);
        p.I_xy = rng.gen_range(-0.01..0.01);
        p.I_yz = rng.gen_range(-0.05..0.05);
        p.N_vdot = p.Y_rdot;
        p.M_wdot = p.Z_qdot;
        if p.validate().is_ok() {
            return p;
        }
    }
}

fn rel_err(got: &[f64], want: &[f64]) -> f64 {
    let scale = want.iter().fold(1.0f64, |m, v| m.max(v.abs()));
    got.iter()
        .zip(want)
        .fold(0.0f64, |m, (a, b)| m.max((a - b).abs()))
        / scale
}

/// The generated Jacobian (hub-preaccumulated forward sweeps) equals the per-entry symbolic
/// Jacobian of the same equations: both evaluated by the graph evaluator, and the generated
/// code itself against the symbolic values.
#[test]
fn hub_jacobian_equals_the_per_entry_symbolic_jacobian() {
    let v = physics::Vehicle::new(PARAMETER_NAMES);
    let rhs = v.rhs();
    let wrt: Vec<Sym> = v.state().into_iter().chain(v.u_in.clone()).collect();
    let symbolic = SymMatrix::jacobian(&rhs, &wrt);
    let hubs = SymMatrix::jacobian_through(&rhs, &wrt, &v.jacobian_hubs(), Mode::Forward);
    let reverse = SymMatrix::jacobian_ad(&rhs, &wrt, Mode::Reverse);
    // Structural zeros agree where the symbolic Jacobian has them.
    for (h, s) in hubs.entries().iter().zip(symbolic.entries()) {
        if s.is_zero() {
            assert!(
                h.is_zero(),
                "a structural zero is not one in the hub Jacobian"
            );
        }
    }
    let state = v.state();
    let mut rng = ChaCha8Rng::seed_from_u64(12);
    for case in 0..16 {
        let params = vehicle(&mut rng, case);
        let x = random_state(&mut rng);
        let (u, c) = random_input(&mut rng);
        let mut values: Vec<(&Sym, f64)> = v.params.iter().zip(params.to_array()).collect();
        values.extend(state.iter().zip(x));
        values.extend(v.u_in.iter().zip(u));
        values.extend(v.current.iter().zip(c));
        let want = evaluate(symbolic.entries(), &values);
        let got = evaluate(hubs.entries(), &values);
        let e = rel_err(&got, &want);
        assert!(e < 1e-12, "case {case}: hub Jacobian differs by {e:e}");
        let e = rel_err(&evaluate(reverse.entries(), &values), &want);
        assert!(
            e < 1e-12,
            "case {case}: reverse-mode Jacobian differs by {e:e}"
        );
        let lin = Vehicle::new(params).unwrap().linearize(&x, &u, &c).unwrap();
        let generated: Vec<f64> = (0..12)
            .flat_map(|i| {
                let mut row = lin.dfdx[i * 12..i * 12 + 12].to_vec();
                row.extend_from_slice(&lin.dfdu[i * 3..i * 3 + 3]);
                row
            })
            .collect();
        let e = rel_err(&generated, &want);
        assert!(e < 1e-9, "case {case}: generated Jacobian differs by {e:e}");
    }
}

/// `linearize_into` gives `linearize`'s result bit for bit into a buffer holding anything (the
/// generated Jacobians must write every entry, symmetric and general), and refuses what
/// `linearize` refuses.
#[test]
fn linearize_into_overwrites_any_buffer_with_linearize_s_result() {
    let mut rng = ChaCha8Rng::seed_from_u64(17);
    for case in 0..100 {
        let vehicle = Vehicle::new(vehicle(&mut rng, case)).unwrap();
        assert_eq!(vehicle.uses_symmetric_rhs(), case.is_multiple_of(2));
        let x = random_state(&mut rng);
        let (u, c) = random_input(&mut rng);
        let want = vehicle.linearize(&x, &u, &c).unwrap();
        let garbage = [f64::NAN, 1e300, -3.0][case % 3];
        let mut got = model::physics::Linearization {
            dx: [garbage; 12],
            dfdx: [garbage; 144],
            dfdu: [garbage; 36],
        };
        vehicle.linearize_into(&x, &u, &c, &mut got).unwrap();
        assert_eq!(got, want, "case {case}");
        let mut bad = x;
        bad[6] = f64::INFINITY; // (not NaN: the error carries the value, and NaN ≠ NaN)
        assert_eq!(
            vehicle.linearize_into(&bad, &u, &c, &mut got),
            Err(vehicle.linearize(&bad, &u, &c).unwrap_err())
        );
    }
}

/// `J v` and `wᵀ J` of the generated sweeps equal the products with the generated Jacobian,
/// and their `dx` is the rhs to the last bit (the same nodes in the same order).
#[test]
fn seeded_products_equal_products_with_the_full_jacobian() {
    let mut rng = ChaCha8Rng::seed_from_u64(13);
    for case in 0..200 {
        let vehicle = Vehicle::new(vehicle(&mut rng, case)).unwrap();
        let x = random_state(&mut rng);
        let (u, c) = random_input(&mut rng);
        let lin = vehicle.linearize(&x, &u, &c).unwrap();
        let vx: [f64; 12] = std::array::from_fn(|_| rng.gen_range(-1.0..1.0));
        let vu: [f64; 3] = std::array::from_fn(|_| rng.gen_range(-1.0..1.0));
        let w: [f64; 12] = std::array::from_fn(|_| rng.gen_range(-1.0..1.0));
        let (dx, jv) = vehicle
            .jacobian_vector_product(&x, &u, &c, &vx, &vu)
            .unwrap();
        assert_eq!(dx, lin.dx, "case {case}: J v's dx must be the rhs");
        let want_jv: Vec<f64> = (0..12)
            .map(|i| {
                (0..12).map(|j| lin.dfdx[i * 12 + j] * vx[j]).sum::<f64>()
                    + (0..3).map(|j| lin.dfdu[i * 3 + j] * vu[j]).sum::<f64>()
            })
            .collect();
        let e = rel_err(&jv, &want_jv);
        assert!(e < 1e-9, "case {case}: J v differs by {e:e}");
        let (dx, wjx, wju) = vehicle.vector_jacobian_product(&x, &u, &c, &w).unwrap();
        assert_eq!(dx, lin.dx, "case {case}: wᵀ J's dx must be the rhs");
        let want_x: Vec<f64> = (0..12)
            .map(|j| (0..12).map(|i| w[i] * lin.dfdx[i * 12 + j]).sum())
            .collect();
        let want_u: Vec<f64> = (0..3)
            .map(|j| (0..12).map(|i| w[i] * lin.dfdu[i * 3 + j]).sum())
            .collect();
        let e = rel_err(&wjx, &want_x).max(rel_err(&wju, &want_u));
        assert!(e < 1e-9, "case {case}: wᵀ J differs by {e:e}");
    }
}

#[test]
fn non_finite_directions_and_weights_are_named_errors() {
    let vehicle = Vehicle::remus100();
    let mut x = [0.0; 12];
    x[6] = 1.5;
    let (u, c) = ([3.0, 0.0, 0.0], [0.0; 3]);
    let mut vx = [0.0; 12];
    vx[3] = f64::NAN;
    let e = vehicle
        .jacobian_vector_product(&x, &u, &c, &vx, &[0.0; 3])
        .unwrap_err();
    assert!(
        matches!(
            e,
            PhysicsError::NotFinite {
                argument: "state direction",
                index: 3,
                ..
            }
        ),
        "{e:?}"
    );
    let e = vehicle
        .jacobian_vector_product(&x, &u, &c, &[0.0; 12], &[0.0, f64::INFINITY, 0.0])
        .unwrap_err();
    assert!(
        matches!(
            e,
            PhysicsError::NotFinite {
                argument: "input direction",
                index: 1,
                ..
            }
        ),
        "{e:?}"
    );
    let mut w = [0.0; 12];
    w[11] = f64::NAN;
    let e = vehicle.vector_jacobian_product(&x, &u, &c, &w).unwrap_err();
    assert!(
        matches!(
            e,
            PhysicsError::NotFinite {
                argument: "weight",
                index: 11,
                ..
            }
        ),
        "{e:?}"
    );
}

/// `RHS_JACOBIAN_PATTERN` is the Jacobian's structure: `.` entries are zero on every random
/// state and vehicle, and every `x` entry is non-zero on some.
#[test]
fn jacobian_pattern_is_the_structure_of_the_generated_jacobian() {
    let pattern = model::generated::RHS_JACOBIAN_PATTERN;
    assert_eq!(pattern.len(), 12);
    let mut seen_nonzero = [[false; 15]; 12];
    let mut rng = ChaCha8Rng::seed_from_u64(14);
    for case in 0..100 {
        let vehicle = Vehicle::new(vehicle(&mut rng, case)).unwrap();
        let x = random_state(&mut rng);
        let (u, c) = random_input(&mut rng);
        let lin = vehicle.linearize(&x, &u, &c).unwrap();
        for (i, row) in pattern.iter().enumerate() {
            assert_eq!(row.len(), 15);
            for (j, mark) in row.chars().enumerate() {
                let value = if j < 12 {
                    lin.dfdx[i * 12 + j]
                } else {
                    lin.dfdu[i * 3 + j - 12]
                };
                if mark == '.' {
                    assert_eq!(value, 0.0, "case {case}: ({i}, {j}) is a structural zero");
                }
                seen_nonzero[i][j] |= value != 0.0;
            }
        }
    }
    for (i, row) in pattern.iter().enumerate() {
        for (j, mark) in row.chars().enumerate() {
            assert_eq!(
                mark == 'x',
                seen_nonzero[i][j],
                "({i}, {j}): pattern says {mark}"
            );
        }
    }
}
