//! The graph against a plain numeric evaluation of the same formulas, and its folding, sharing
//! and differentiation rules.

use codegen::{evaluate, Graph, SymMatrix, VarKind};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

#[test]
fn hash_consing_shares_equal_expressions() {
    let g = Graph::new();
    let a = g.var("a", VarKind::Runtime);
    let b = g.var("b", VarKind::Runtime);
    let e1 = (&a * &b).sin() + &a;
    let before = g.node_count();
    let e2 = (&b * &a).sin() + &a; // commuted product: same node
    assert_eq!(e1, e2);
    assert_eq!(
        g.node_count(),
        before,
        "rebuilding an expression must not add nodes"
    );
}

#[test]
fn folding_identities() {
    let g = Graph::new();
    let x = g.var("x", VarKind::Runtime);
    let zero = g.constant(0.0);
    let one = g.constant(1.0);
    assert_eq!(&x + &zero, x);
    assert_eq!(&x * &one, x);
    assert!((&x * &zero).is_zero());
    assert!((&x - &x).is_zero());
    assert_eq!(-(-&x), x);
    assert_eq!(&x / &one, x);
    assert_eq!((&x / &x).as_const(), Some(1.0));
    assert_eq!((g.constant(2.0) * g.constant(3.5)).as_const(), Some(7.0));
    assert_eq!(x.powi(1), x);
    assert_eq!(x.powi(0).as_const(), Some(1.0));
    assert_eq!((-&x).abs(), x.abs());
    assert_eq!(g.constant(0.0).sin().as_const(), Some(0.0));
    assert_eq!(&x + &(-&g.constant(1.0) * &x), &x - &x);
}

#[test]
fn evaluator_matches_plain_rust() {
    let g = Graph::new();
    let x = g.var("x", VarKind::Runtime);
    let y = g.var("y", VarKind::Parameter);
    let exprs = vec![
        &x + &y,
        &x - &y,
        &x * &y,
        &x / &y,
        -&x,
        x.sin(),
        x.cos(),
        x.tan(),
        x.abs(),
        x.sign(),
        y.abs().sqrt(),
        x.powi(3),
        y.powi(-2),
        (&x * &y).sin() * x.cos() / (1.0 + y.powi(2)),
    ];
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    for _ in 0..200 {
        let (xv, yv): (f64, f64) = (rng.gen_range(-3.0..3.0), rng.gen_range(-3.0..3.0));
        let got = evaluate(&exprs, &[(&x, xv), (&y, yv)]);
        let want = [
            xv + yv,
            xv - yv,
            xv * yv,
            xv / yv,
            -xv,
            xv.sin(),
            xv.cos(),
            xv.tan(),
            xv.abs(),
            codegen::sign(xv),
            yv.abs().sqrt(),
            xv.powi(3),
            yv.powi(-2),
            (xv * yv).sin() * xv.cos() / (1.0 + yv.powi(2)),
        ];
        for (k, (a, b)) in got.iter().zip(want).enumerate() {
            assert!(
                (a - b).abs() <= 1e-14 * (1.0 + b.abs()),
                "expr {k}: {a} vs {b}"
            );
        }
    }
}

#[test]
fn missing_variable_evaluates_to_nan() {
    let g = Graph::new();
    let x = g.var("x", VarKind::Runtime);
    let y = g.var("y", VarKind::Runtime);
    let v = evaluate(&[&x + &y], &[(&x, 1.0)]);
    assert!(v[0].is_nan());
}

#[test]
fn derivatives_match_central_differences() {
    let g = Graph::new();
    let x = g.var("x", VarKind::Runtime);
    let y = g.var("y", VarKind::Runtime);
    let f = (&x * &y).sin() * x.cos() / (2.0 + y.powi(2))
        + (&x * &x + 1.0).sqrt()
        + x.tan() * y.abs() * &y
        - y.powi(3) / (1.5 + x.cos());
    let fx = f.diff(&x);
    let fy = f.diff(&y);
    let mut rng = ChaCha8Rng::seed_from_u64(11);
    for _ in 0..200 {
        let (xv, yv): (f64, f64) = (rng.gen_range(-1.2..1.2), rng.gen_range(-2.0..2.0));
        let h = 1e-6;
        let at = |a: f64, b: f64| evaluate(std::slice::from_ref(&f), &[(&x, a), (&y, b)])[0];
        let dx = (at(xv + h, yv) - at(xv - h, yv)) / (2.0 * h);
        let dy = (at(xv, yv + h) - at(xv, yv - h)) / (2.0 * h);
        let got = evaluate(&[fx.clone(), fy.clone()], &[(&x, xv), (&y, yv)]);
        assert!(
            (got[0] - dx).abs() < 1e-6 * (1.0 + dx.abs()),
            "df/dx {} vs {dx}",
            got[0]
        );
        assert!(
            (got[1] - dy).abs() < 1e-6 * (1.0 + dy.abs()),
            "df/dy {} vs {dy}",
            got[1]
        );
    }
}

#[test]
fn derivative_is_memoised_and_structural_zero_when_independent() {
    let g = Graph::new();
    let x = g.var("x", VarKind::Runtime);
    let y = g.var("y", VarKind::Runtime);
    let f = x.sin() * x.cos();
    assert!(f.diff(&y).is_zero());
    let d1 = f.diff(&x);
    let n = g.node_count();
    let d2 = f.diff(&x);
    assert_eq!(d1, d2);
    assert_eq!(g.node_count(), n);
}

#[test]
fn spd_inverse_times_matrix_is_identity() {
    let g = Graph::new();
    let mut rng = ChaCha8Rng::seed_from_u64(3);
    // A random SPD 6x6 with symbolic entries: A = L Lᵀ + I.
    let vars: Vec<_> = (0..36)
        .map(|k| g.var(&format!("a{k}"), VarKind::Parameter))
        .collect();
    let a = SymMatrix::from_fn(6, 6, |i, j| vars[i * 6 + j].clone());
    let inv = a.inverse_spd();
    let prod = &a * &inv;
    let l: Vec<f64> = (0..36).map(|_| rng.gen_range(-1.0..1.0)).collect();
    let mut values = Vec::new();
    for i in 0..6 {
        for j in 0..6 {
            let mut s = if i == j { 1.0 } else { 0.0 };
            for k in 0..6 {
                s += l[i * 6 + k] * l[j * 6 + k];
            }
            values.push((&vars[i * 6 + j], s));
        }
    }
    let got = evaluate(prod.entries(), &values);
    for i in 0..6 {
        for j in 0..6 {
            let want = if i == j { 1.0 } else { 0.0 };
            assert!(
                (got[i * 6 + j] - want).abs() < 1e-12,
                "({i},{j}) = {}",
                got[i * 6 + j]
            );
        }
    }
}

#[test]
fn skew_matrix_is_the_cross_product() {
    let g = Graph::new();
    let a: Vec<_> = ["a0", "a1", "a2"]
        .iter()
        .map(|n| g.var(n, VarKind::Runtime))
        .collect();
    let b: Vec<_> = ["b0", "b1", "b2"]
        .iter()
        .map(|n| g.var(n, VarKind::Runtime))
        .collect();
    let axb = &SymMatrix::skew(&a) * &SymMatrix::column(b.clone());
    let (av, bv) = ([1.0, -2.0, 0.5], [0.3, 4.0, -1.0]);
    let vals: Vec<_> = a.iter().zip(av).chain(b.iter().zip(bv)).collect();
    let vals: Vec<_> = vals.into_iter().collect();
    let got = evaluate(axb.entries(), &vals);
    let want = [
        av[1] * bv[2] - av[2] * bv[1],
        av[2] * bv[0] - av[0] * bv[2],
        av[0] * bv[1] - av[1] * bv[0],
    ];
    for k in 0..3 {
        assert!((got[k] - want[k]).abs() < 1e-15);
    }
}

#[test]
fn substitution_bakes_values_and_refolds() {
    let g = Graph::new();
    let x = g.var("x", VarKind::Runtime);
    let k = g.var("k", VarKind::Parameter);
    let f = &k * x.sin() + k.powi(2);
    let baked = g.substitute(std::slice::from_ref(&f), &[(k.clone(), g.constant(0.0))]);
    assert!(
        baked[0].is_zero(),
        "k = 0 must fold the whole expression away"
    );
    let baked = g.substitute(std::slice::from_ref(&f), &[(k.clone(), g.constant(2.0))]);
    let v = evaluate(&baked, &[(&x, 0.3)]);
    assert!((v[0] - (2.0 * 0.3f64.sin() + 4.0)).abs() < 1e-15);
}
