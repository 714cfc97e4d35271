//! Ours beside CasADi's C code for the same equations, timed in one run on identical inputs.
//!
//! `cargo xtask bench` writes CasADi's code (`benches/casadi/prestero.py`, the equations of
//! `build/physics.rs` written again in CasADi, every vehicle parameter a run-time input),
//! compiles it with the system C compiler at `-O3` and links it here. Run without it, this
//! bench says so and measures nothing. Before timing, both sides are evaluated on the same
//! inputs and must agree (relative 1e-10: the order of operations differs).

#[cfg(casadi_baseline)]
mod baseline {
    use std::hint::black_box;

    use criterion::Criterion;
    use model::physics::index;
    use model::{Vehicle, VehicleParams};

    type CasadiInt = i64;
    type Eval = unsafe extern "C" fn(
        arg: *const *const f64,
        res: *const *mut f64,
        iw: *mut CasadiInt,
        w: *mut f64,
        mem: i32,
    ) -> i32;
    type Work = unsafe extern "C" fn(
        sz_arg: *mut CasadiInt,
        sz_res: *mut CasadiInt,
        sz_iw: *mut CasadiInt,
        sz_w: *mut CasadiInt,
    ) -> i32;

    extern "C" {
        fn cas_precompute(
            arg: *const *const f64,
            res: *const *mut f64,
            iw: *mut CasadiInt,
            w: *mut f64,
            mem: i32,
        ) -> i32;
        fn cas_precompute_work(
            a: *mut CasadiInt,
            r: *mut CasadiInt,
            iw: *mut CasadiInt,
            w: *mut CasadiInt,
        ) -> i32;
        fn cas_rhs(
            arg: *const *const f64,
            res: *const *mut f64,
            iw: *mut CasadiInt,
            w: *mut f64,
            mem: i32,
        ) -> i32;
        fn cas_rhs_work(
            a: *mut CasadiInt,
            r: *mut CasadiInt,
            iw: *mut CasadiInt,
            w: *mut CasadiInt,
        ) -> i32;
        fn cas_rk4(
            arg: *const *const f64,
            res: *const *mut f64,
            iw: *mut CasadiInt,
            w: *mut f64,
            mem: i32,
        ) -> i32;
        fn cas_rk4_work(
            a: *mut CasadiInt,
            r: *mut CasadiInt,
            iw: *mut CasadiInt,
            w: *mut CasadiInt,
        ) -> i32;
        fn cas_jac(
            arg: *const *const f64,
            res: *const *mut f64,
            iw: *mut CasadiInt,
            w: *mut f64,
            mem: i32,
        ) -> i32;
        fn cas_jac_work(
            a: *mut CasadiInt,
            r: *mut CasadiInt,
            iw: *mut CasadiInt,
            w: *mut CasadiInt,
        ) -> i32;
        fn prestero_casadi_casadi_int_size() -> i32;
    }

    /// One CasADi function with its work arrays, allocated once.
    struct Casadi {
        eval: Eval,
        iw: Vec<CasadiInt>,
        w: Vec<f64>,
    }

    impl Casadi {
        fn new(eval: Eval, work: Work) -> Self {
            let (mut a, mut r, mut iw, mut w) = (0, 0, 0, 0);
            // SAFETY: CasADi's work query only writes the four sizes.
            let rc = unsafe { work(&mut a, &mut r, &mut iw, &mut w) };
            assert_eq!(rc, 0, "CasADi work query failed");
            Self {
                eval,
                iw: vec![0; iw as usize],
                w: vec![0.0; w as usize],
            }
        }

        /// Evaluates with inputs and outputs of the sizes the function was generated for.
        #[inline(always)]
        fn call(&mut self, args: &[*const f64], res: &[*mut f64]) {
            // SAFETY: the pointers are arrays of the sizes of the generated function's
            // arguments (checked against ours before any timing), work arrays as queried.
            let rc = unsafe {
                (self.eval)(
                    args.as_ptr(),
                    res.as_ptr(),
                    self.iw.as_mut_ptr(),
                    self.w.as_mut_ptr(),
                    0,
                )
            };
            debug_assert_eq!(rc, 0);
        }
    }

    fn inputs() -> ([f64; 12], [f64; 3], [f64; 3]) {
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

    fn assert_close(what: &str, ours: &[f64], theirs: &[f64]) {
        assert_eq!(ours.len(), theirs.len(), "{what}: lengths");
        let scale = ours.iter().fold(1.0f64, |m, v| m.max(v.abs()));
        for (i, (a, b)) in ours.iter().zip(theirs).enumerate() {
            assert!(
                (a - b).abs() <= 1e-10 * scale,
                "{what}[{i}]: ours {a:e}, CasADi {b:e}: the two models disagree"
            );
        }
    }

    /// CasADi's dense outputs are column-major; ours are row-major.
    fn transpose(col_major: &[f64], rows: usize, cols: usize) -> Vec<f64> {
        let mut out = vec![0.0; rows * cols];
        for i in 0..rows {
            for j in 0..cols {
                out[i * cols + j] = col_major[j * rows + i];
            }
        }
        out
    }

    pub fn benches(c: &mut Criterion) {
        // SAFETY: a constant query of the linked library.
        let int_size = unsafe { prestero_casadi_casadi_int_size() };
        assert_eq!(int_size, 8, "CasADi's casadi_int must be 64-bit");
        let params = VehicleParams::remus100();
        let p = params.to_array();
        let vehicle = Vehicle::new(params).unwrap();
        let (x, u, cur) = inputs();
        let h = [0.02];

        let mut pre = Casadi::new(cas_precompute, cas_precompute_work);
        let mut minv = [0.0; 36];
        pre.call(&[p.as_ptr()], &[minv.as_mut_ptr()]);
        let mut rhs = Casadi::new(cas_rhs, cas_rhs_work);
        let mut rk4 = Casadi::new(cas_rk4, cas_rk4_work);
        let mut jac = Casadi::new(cas_jac, cas_jac_work);
        let args = [
            x.as_ptr(),
            u.as_ptr(),
            cur.as_ptr(),
            p.as_ptr(),
            minv.as_ptr(),
        ];
        let rk4_args = [
            x.as_ptr(),
            u.as_ptr(),
            cur.as_ptr(),
            p.as_ptr(),
            minv.as_ptr(),
            h.as_ptr(),
        ];

        // Same numbers first.
        let mut dx = [0.0; 12];
        rhs.call(&args, &[dx.as_mut_ptr()]);
        assert_close("rhs", &vehicle.rhs(&x, &u, &cur).unwrap(), &dx);
        let mut x_next = [0.0; 12];
        rk4.call(&rk4_args, &[x_next.as_mut_ptr()]);
        assert_close(
            "rk4",
            &vehicle.rk4_step(&x, &u, &cur, h[0]).unwrap(),
            &x_next,
        );
        let (mut jdx, mut dfdx, mut dfdu) = ([0.0; 12], [0.0; 144], [0.0; 36]);
        jac.call(
            &args,
            &[jdx.as_mut_ptr(), dfdx.as_mut_ptr(), dfdu.as_mut_ptr()],
        );
        let lin = vehicle.linearize(&x, &u, &cur).unwrap();
        assert_close("jacobian dx", &lin.dx, &jdx);
        assert_close("dfdx", &lin.dfdx, &transpose(&dfdx, 12, 12));
        assert_close("dfdu", &lin.dfdu, &transpose(&dfdu, 12, 3));
        let pc_sym = model::generated::rhs_jacobian_symmetric_precompute(&p);
        let (mut sdx, mut sfx, mut sfu) = ([0.0; 12], [0.0; 144], [0.0; 36]);
        model::generated::rhs_jacobian_symmetric(
            &x, &u, &cur, &pc_sym, &mut sdx, &mut sfx, &mut sfu,
        );
        assert_close("symmetric dfdx", &sfx, &transpose(&dfdx, 12, 12));
        assert_close("symmetric dfdu", &sfu, &transpose(&dfdu, 12, 3));
        println!("CasADi baseline: rhs, RK4 step and Jacobians agree with ours (rel. 1e-10)");

        let pc_general = model::generated::rhs_precompute(&p);
        let pc_jacobian = model::generated::rhs_jacobian_precompute(&p);

        let mut g = c.benchmark_group("casadi_rhs");
        g.bench_function("casadi", |b| {
            b.iter(|| {
                let mut dx = [0.0; 12];
                let args = [
                    black_box(&x).as_ptr(),
                    black_box(&u).as_ptr(),
                    black_box(&cur).as_ptr(),
                    p.as_ptr(),
                    minv.as_ptr(),
                ];
                rhs.call(&args, &[dx.as_mut_ptr()]);
                dx
            })
        });
        g.bench_function("ours_checked", |b| {
            b.iter(|| {
                vehicle
                    .rhs(black_box(&x), black_box(&u), black_box(&cur))
                    .unwrap()
            })
        });
        g.bench_function("ours_general_unchecked", |b| {
            b.iter(|| {
                let mut dx = [0.0; 12];
                model::generated::rhs(
                    black_box(&x),
                    black_box(&u),
                    black_box(&cur),
                    &pc_general,
                    &mut dx,
                );
                dx
            })
        });
        g.finish();

        let mut g = c.benchmark_group("casadi_rk4_step");
        g.bench_function("casadi", |b| {
            b.iter(|| {
                let mut out = [0.0; 12];
                let args = [
                    black_box(&x).as_ptr(),
                    black_box(&u).as_ptr(),
                    black_box(&cur).as_ptr(),
                    p.as_ptr(),
                    minv.as_ptr(),
                    h.as_ptr(),
                ];
                rk4.call(&args, &[out.as_mut_ptr()]);
                out
            })
        });
        g.bench_function("ours_checked", |b| {
            b.iter(|| {
                vehicle
                    .rk4_step(black_box(&x), black_box(&u), black_box(&cur), 0.02)
                    .unwrap()
            })
        });
        g.finish();

        let mut g = c.benchmark_group("casadi_jacobian");
        g.bench_function("casadi", |b| {
            b.iter(|| {
                let (mut dx, mut fx, mut fu) = ([0.0; 12], [0.0; 144], [0.0; 36]);
                let args = [
                    black_box(&x).as_ptr(),
                    black_box(&u).as_ptr(),
                    black_box(&cur).as_ptr(),
                    p.as_ptr(),
                    minv.as_ptr(),
                ];
                jac.call(&args, &[dx.as_mut_ptr(), fx.as_mut_ptr(), fu.as_mut_ptr()]);
                (dx, fx, fu)
            })
        });
        g.bench_function("ours_checked", |b| {
            b.iter(|| {
                vehicle
                    .linearize(black_box(&x), black_box(&u), black_box(&cur))
                    .unwrap()
            })
        });
        let pc_jacobian_symmetric = model::generated::rhs_jacobian_symmetric_precompute(&p);
        g.bench_function("ours_symmetric_unchecked", |b| {
            b.iter(|| {
                let (mut dx, mut fx, mut fu) = ([0.0; 12], [0.0; 144], [0.0; 36]);
                model::generated::rhs_jacobian_symmetric(
                    black_box(&x),
                    black_box(&u),
                    black_box(&cur),
                    &pc_jacobian_symmetric,
                    &mut dx,
                    &mut fx,
                    &mut fu,
                );
                (dx, fx, fu)
            })
        });
        // What `linearize` did before the symmetric Jacobian and the branch-free finite checks:
        // the general code and short-circuiting `is_finite` scans (for a before/after ratio
        // within one run).
        g.bench_function("ours_checked_before", |b| {
            b.iter(|| {
                let (x, u, cur) = (black_box(&x), black_box(&u), black_box(&cur));
                let ok_in = x.iter().chain(u).chain(cur).all(|v| v.is_finite());
                let (mut dx, mut fx, mut fu) = ([0.0; 12], [0.0; 144], [0.0; 36]);
                model::generated::rhs_jacobian(x, u, cur, &pc_jacobian, &mut dx, &mut fx, &mut fu);
                let ok = ok_in && dx.iter().chain(&fx).chain(&fu).all(|v| v.is_finite());
                ok.then_some((dx, fx, fu))
            })
        });
        g.bench_function("ours_unchecked", |b| {
            b.iter(|| {
                let (mut dx, mut fx, mut fu) = ([0.0; 12], [0.0; 144], [0.0; 36]);
                model::generated::rhs_jacobian(
                    black_box(&x),
                    black_box(&u),
                    black_box(&cur),
                    &pc_jacobian,
                    &mut dx,
                    &mut fx,
                    &mut fu,
                );
                (dx, fx, fu)
            })
        });
        g.finish();
    }
}

#[cfg(casadi_baseline)]
criterion::criterion_group!(casadi, baseline::benches);
#[cfg(casadi_baseline)]
criterion::criterion_main!(casadi);

#[cfg(not(casadi_baseline))]
fn main() {
    println!(
        "CasADi baseline skipped: this bench was built without CASADI_BASELINE_LIB; \
         `cargo xtask bench` builds CasADi's code and runs it"
    );
}
