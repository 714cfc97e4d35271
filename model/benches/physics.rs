//! Generated physics against the nalgebra reference, side by side in one run.
//! `cargo bench -p model --bench physics`; results go to BENCHMARKS.md.

use std::hint::black_box;

use criterion::{criterion_group, criterion_main, Criterion};
use model::physics::{index, rhs_baked_remus100};
use model::{reference, Vehicle, VehicleParams};
use nalgebra::Vector6;

fn state() -> ([f64; 12], [f64; 3], [f64; 3]) {
    let mut x = [0.0; 12];
    x[index::Z] = 5.0;
    x[index::PHI] = 0.05;
    x[index::THETA] = -0.1;
    x[index::PSI] = 0.7;
    x[index::U] = 1.5;
    x[index::V] = 0.05;
    x[index::W] = -0.03;
    x[index::P] = 0.02;
    x[index::Q] = 0.01;
    x[index::R] = 0.1;
    (x, [3.86, 0.05, -0.1], [0.1, 0.2, 0.0])
}

fn benches(c: &mut Criterion) {
    let params = VehicleParams::remus100();
    let vehicle = Vehicle::new(params).unwrap();
    let m_inv = reference::mass_matrix(&params).try_inverse().unwrap();
    let (x, u, cur) = state();

    let mut g = c.benchmark_group("rhs");
    g.bench_function("generated", |b| {
        b.iter(|| {
            vehicle
                .rhs(black_box(&x), black_box(&u), black_box(&cur))
                .unwrap()
        })
    });
    let pc = model::generated::rhs_precompute(&params.to_array());
    g.bench_function("generated_general_unchecked", |b| {
        b.iter(|| {
            let mut dx = [0.0; 12];
            model::generated::rhs(black_box(&x), black_box(&u), black_box(&cur), &pc, &mut dx);
            dx
        })
    });
    g.bench_function("generated_baked_params", |b| {
        b.iter(|| rhs_baked_remus100(black_box(&x), black_box(&u), black_box(&cur)))
    });
    g.bench_function("reference_precomputed_minv", |b| {
        b.iter(|| {
            reference::rhs_with_mass_inverse(
                &params,
                &m_inv,
                black_box(&x),
                black_box(&u),
                black_box(&cur),
            )
            .unwrap()
        })
    });
    g.bench_function("reference_lu", |b| {
        b.iter(|| reference::rhs(&params, black_box(&x), black_box(&u), black_box(&cur)).unwrap())
    });
    g.finish();

    let mut g = c.benchmark_group("rk4_step");
    g.bench_function("generated", |b| {
        b.iter(|| {
            vehicle
                .rk4_step(black_box(&x), black_box(&u), black_box(&cur), 0.02)
                .unwrap()
        })
    });
    g.bench_function("reference_precomputed_minv", |b| {
        b.iter(|| {
            let f = |s: &[f64; 12]| {
                reference::rhs_with_mass_inverse(&params, &m_inv, s, &u, &cur).unwrap()
            };
            let h = 0.02;
            let x = black_box(&x);
            let add = |a: &[f64; 12], k: &[f64; 12], c: f64| {
                std::array::from_fn::<f64, 12, _>(|i| a[i] + c * k[i])
            };
            let k1 = f(x);
            let k2 = f(&add(x, &k1, h / 2.0));
            let k3 = f(&add(x, &k2, h / 2.0));
            let k4 = f(&add(x, &k3, h));
            std::array::from_fn::<f64, 12, _>(|i| {
                x[i] + h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i])
            })
        })
    });
    g.finish();

    let mut g = c.benchmark_group("jacobian");
    g.bench_function("generated", |b| {
        b.iter(|| {
            vehicle
                .linearize(black_box(&x), black_box(&u), black_box(&cur))
                .unwrap()
        })
    });
    // One seeded product each (what the FMUs' directional and adjoint derivatives compute).
    let (x_dir, u_dir) = (
        [
            0.1, -0.2, 0.3, 0.01, -0.02, 0.03, 0.5, -0.4, 0.3, 0.2, -0.1, 0.05,
        ],
        [1.0, 0.1, -0.1],
    );
    g.bench_function("jacobian_vector_product", |b| {
        b.iter(|| {
            vehicle
                .jacobian_vector_product(
                    black_box(&x),
                    black_box(&u),
                    black_box(&cur),
                    black_box(&x_dir),
                    black_box(&u_dir),
                )
                .unwrap()
        })
    });
    g.bench_function("vector_jacobian_product", |b| {
        b.iter(|| {
            vehicle
                .vector_jacobian_product(
                    black_box(&x),
                    black_box(&u),
                    black_box(&cur),
                    black_box(&x_dir),
                )
                .unwrap()
        })
    });
    g.bench_function("central_differences_of_generated_rhs", |b| {
        b.iter(|| {
            let x = black_box(x);
            let mut jac = [0.0; 180];
            for j in 0..15 {
                let h = 1e-6;
                let (mut xp, mut xm, mut up, mut um) = (x, x, u, u);
                if j < 12 {
                    xp[j] += h;
                    xm[j] -= h;
                } else {
                    up[j - 12] += h;
                    um[j - 12] -= h;
                }
                let fp = vehicle.rhs(&xp, &up, &cur).unwrap();
                let fm = vehicle.rhs(&xm, &um, &cur).unwrap();
                for i in 0..12 {
                    jac[i * 15 + j] = (fp[i] - fm[i]) / (2.0 * h);
                }
            }
            jac
        })
    });
    g.finish();

    let eta: [f64; 6] = x[..6].try_into().unwrap();
    let nu: [f64; 6] = x[6..].try_into().unwrap();
    let (eta_v, nu_v) = (
        Vector6::from_column_slice(&eta),
        Vector6::from_column_slice(&nu),
    );
    let mut g = c.benchmark_group("earth_fixed");
    g.bench_function("generated", |b| {
        b.iter(|| {
            vehicle
                .earth_fixed(black_box(&eta), black_box(&nu))
                .unwrap()
        })
    });
    g.bench_function("reference", |b| {
        b.iter(|| reference::earth_fixed(&params, black_box(&eta_v), black_box(&nu_v)).unwrap())
    });
    g.finish();

    // What a unit instance pays to build its vehicle: the validation and every precompute
    // step (rhs, Jacobian, products, earth-fixed, actuated terms, regressors), and the preset.
    let mut g = c.benchmark_group("construction");
    g.bench_function("vehicle_new", |b| {
        b.iter(|| Vehicle::new(black_box(params)).unwrap())
    });
    g.bench_function("remus100_params", |b| b.iter(VehicleParams::remus100));
    g.finish();
}

criterion_group!(physics, benches);
criterion_main!(physics);
