//! Forward and reverse mode, sparsity and hub-preaccumulated Jacobians against the memoised
//! symbolic derivative and against the numeric evaluator, on random expressions that use every
//! operation.

use codegen::{evaluate, Graph, Mode, Sym, SymMatrix, VarKind};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// A random expression over `vars` of about `depth` levels; every operation can appear, with
/// arguments kept where the operation is smooth (divisors and square-root arguments ≥ 1).
fn random_expr(rng: &mut ChaCha8Rng, vars: &[Sym], depth: u32) -> Sym {
    let g = vars[0].graph().clone();
    if depth == 0 || rng.gen_bool(0.15) {
        return if rng.gen_bool(0.8) {
            vars[rng.gen_range(0..vars.len())].clone()
        } else {
            g.constant(rng.gen_range(-2.0..2.0))
        };
    }
    let a = random_expr(rng, vars, depth - 1);
    match rng.gen_range(0..12) {
        0 => &a + &random_expr(rng, vars, depth - 1),
        1 => &a - &random_expr(rng, vars, depth - 1),
        2 | 3 => &a * &random_expr(rng, vars, depth - 1),
        4 => &a / &(1.0 + random_expr(rng, vars, depth - 1).powi(2)),
        5 => -&a,
        6 => a.sin(),
        7 => a.cos(),
        8 => (&a * 0.3).sin().tan(),
        9 => (&a + 3.5).abs(),
        10 => (1.0 + a.powi(2)).sqrt(),
        _ => a.powi(rng.gen_range(-2..4)),
    }
}

struct Case {
    vars: Vec<Sym>,
    outputs: Vec<Sym>,
}

fn random_case(rng: &mut ChaCha8Rng, n_vars: usize, n_out: usize) -> Case {
    let g = Graph::new();
    let vars: Vec<Sym> = (0..n_vars)
        .map(|i| g.var(&format!("x{i}"), VarKind::Runtime))
        .collect();
    // Shared subexpressions: the outputs are built from a common pool, as real models are.
    let mut pool = vars.clone();
    for _ in 0..4 {
        let e = random_expr(rng, &pool, 3);
        pool.push(e);
    }
    let outputs = (0..n_out).map(|_| random_expr(rng, &pool, 3)).collect();
    Case { vars, outputs }
}

fn point(rng: &mut ChaCha8Rng, vars: &[Sym]) -> Vec<(Sym, f64)> {
    vars.iter()
        .map(|v| (v.clone(), rng.gen_range(-1.2..1.2)))
        .collect()
}

fn eval_at(exprs: &[Sym], at: &[(Sym, f64)]) -> Vec<f64> {
    let values: Vec<(&Sym, f64)> = at.iter().map(|(s, v)| (s, *v)).collect();
    evaluate(exprs, &values)
}

fn assert_close(what: &str, got: &[f64], want: &[f64]) {
    assert_eq!(got.len(), want.len(), "{what}: lengths");
    for (i, (a, b)) in got.iter().zip(want).enumerate() {
        let tol = 1e-11 * (1.0 + b.abs());
        assert!(
            (a - b).abs() <= tol || (a.is_nan() && b.is_nan()),
            "{what}[{i}]: {a:e} vs {b:e}"
        );
    }
}

#[test]
fn unit_forward_sweep_builds_the_symbolic_derivative_itself() {
    let mut rng = ChaCha8Rng::seed_from_u64(1);
    for _ in 0..20 {
        let c = random_case(&mut rng, 3, 3);
        let g = c.vars[0].graph().clone();
        for x in &c.vars {
            let one = g.constant(1.0);
            let fwd = g.forward(&c.outputs, &[(x.clone(), one)], "t");
            for (f, t) in c.outputs.iter().zip(&fwd) {
                assert_eq!(&f.diff(x), t, "forward sweep and diff must be one node");
            }
        }
    }
}

#[test]
fn jacobian_vector_and_vector_jacobian_products_equal_the_full_jacobian() {
    let mut rng = ChaCha8Rng::seed_from_u64(2);
    for _ in 0..30 {
        let c = random_case(&mut rng, 4, 3);
        let g = c.vars[0].graph().clone();
        let seeds: Vec<Sym> = (0..4)
            .map(|i| g.var(&format!("v{i}"), VarKind::Runtime))
            .collect();
        let weights: Vec<Sym> = (0..3)
            .map(|i| g.var(&format!("w{i}"), VarKind::Runtime))
            .collect();
        let pairs: Vec<(Sym, Sym)> = c.vars.iter().cloned().zip(seeds.clone()).collect();
        let jv = g.forward(&c.outputs, &pairs, "v");
        let wj = g.reverse(&c.outputs, &weights, &c.vars);
        let jac = SymMatrix::jacobian(&c.outputs, &c.vars);
        let mut at = point(&mut rng, &c.vars);
        let v: Vec<f64> = (0..4).map(|_| rng.gen_range(-1.0..1.0)).collect();
        let w: Vec<f64> = (0..3).map(|_| rng.gen_range(-1.0..1.0)).collect();
        at.extend(seeds.iter().cloned().zip(v.iter().copied()));
        at.extend(weights.iter().cloned().zip(w.iter().copied()));
        let j = eval_at(jac.entries(), &at);
        let want_jv: Vec<f64> = (0..3)
            .map(|i| (0..4).map(|k| j[i * 4 + k] * v[k]).sum())
            .collect();
        let want_wj: Vec<f64> = (0..4)
            .map(|k| (0..3).map(|i| w[i] * j[i * 4 + k]).sum())
            .collect();
        assert_close("J v", &eval_at(&jv, &at), &want_jv);
        assert_close("wᵀ J", &eval_at(&wj, &at), &want_wj);
    }
}

#[test]
fn forward_reverse_and_hub_jacobians_equal_the_symbolic_jacobian() {
    let mut rng = ChaCha8Rng::seed_from_u64(3);
    for _ in 0..30 {
        let c = random_case(&mut rng, 3, 4);
        // Hubs: intermediate nodes, one of them built on another (nested).
        let h0 = (&c.vars[0] * &c.vars[1]).sin();
        let h1 = &h0 + c.vars[2].cos();
        let outputs: Vec<Sym> = c
            .outputs
            .iter()
            .map(|o| o * &h1 + h0.powi(2) - o.cos() * &c.vars[0])
            .collect();
        let symbolic = SymMatrix::jacobian(&outputs, &c.vars);
        let at = point(&mut rng, &c.vars);
        let want = eval_at(symbolic.entries(), &at);
        for (what, m) in [
            (
                "forward",
                SymMatrix::jacobian_ad(&outputs, &c.vars, Mode::Forward),
            ),
            (
                "reverse",
                SymMatrix::jacobian_ad(&outputs, &c.vars, Mode::Reverse),
            ),
            (
                "hubs, forward",
                SymMatrix::jacobian_through(
                    &outputs,
                    &c.vars,
                    &[h1.clone(), h0.clone()],
                    Mode::Forward,
                ),
            ),
            (
                "hubs, reverse",
                SymMatrix::jacobian_through(
                    &outputs,
                    &c.vars,
                    &[h0.clone(), h1.clone()],
                    Mode::Reverse,
                ),
            ),
        ] {
            assert_close(what, &eval_at(m.entries(), &at), &want);
            for (e, s) in m.entries().iter().zip(symbolic.entries()) {
                if s.is_zero() {
                    assert!(e.is_zero(), "{what}: a structural zero is not one here");
                }
            }
        }
    }
}

#[test]
fn a_seed_on_an_intermediate_node_treats_it_as_independent() {
    let g = Graph::new();
    let x = g.var("x", VarKind::Runtime);
    let y = g.var("y", VarKind::Runtime);
    let z = (&x * &y).sin(); // the hub
    let f = &z * &z * &x + &y; // z² x + y
                               // ∂f/∂z with x, y fixed: 2 z x.
    let one = g.constant(1.0);
    let dfdz = g.forward(std::slice::from_ref(&f), &[(z.clone(), one.clone())], "z");
    let at = [(&x, 0.7), (&y, -0.4)];
    let zv = (0.7f64 * -0.4).sin();
    assert!((evaluate(&dfdz, &at)[0] - 2.0 * zv * 0.7).abs() < 1e-15);
    let rev = g.reverse(&[f], &[one], &[z.clone(), x.clone()]);
    let r = evaluate(&rev, &at);
    assert!((r[0] - 2.0 * zv * 0.7).abs() < 1e-15, "∂f/∂z");
    assert!((r[1] - zv * zv).abs() < 1e-15, "∂f/∂x with z fixed");
}

#[test]
fn sparsity_is_the_pattern_of_the_symbolic_jacobian() {
    let g = Graph::new();
    let x: Vec<Sym> = (0..4)
        .map(|i| g.var(&format!("x{i}"), VarKind::Runtime))
        .collect();
    let p = g.var("p", VarKind::Parameter);
    let f = vec![
        &x[0] * &x[1],
        x[2].sin() * &p,
        &x[3] - &x[3] + &x[0], // the x3 terms cancel structurally
        p.cos(),
    ];
    let pattern = g.sparsity(&f, &x);
    let jac = SymMatrix::jacobian(&f, &x);
    for i in 0..f.len() {
        for j in 0..x.len() {
            assert_eq!(pattern[i][j], !jac.get(i, j).is_zero(), "({i}, {j})");
        }
    }
    assert_eq!(pattern[0], [true, true, false, false]);
    assert_eq!(pattern[3], [false; 4]);
}

#[test]
fn parameter_only_factors_of_a_hub_jacobian_are_parameter_only() {
    // f = P (A z) with z = sin x: ∂f/∂z = P A is a parameter product, so the emitted code
    // multiplies only the run-time part cos x by precomputed values.
    let g = Graph::new();
    let x = g.var("x", VarKind::Runtime);
    let a = g.var("a", VarKind::Parameter);
    let p = g.var("p", VarKind::Parameter);
    let z = x.sin();
    let f = &p * &(&a * &z);
    let m = SymMatrix::jacobian_through(&[f], std::slice::from_ref(&x), &[z], Mode::Forward);
    let text = m.get(0, 0).to_text();
    assert!(text.contains("cos(x)"), "{text}");
    let v = evaluate(&[m.get(0, 0).clone()], &[(&x, 0.3), (&a, 2.0), (&p, -1.5)]);
    assert!((v[0] - 2.0 * -1.5 * 0.3f64.cos()).abs() < 1e-15);
}
