//! Ours beside CasADi's C code for the same equations, timed in one run on identical inputs.
//!
//! `cargo xtask bench` writes CasADi's code (`benches/casadi/prestero.py`, the equations of
//! `build/physics.rs` written again in CasADi, every vehicle parameter a run-time input),
//! compiles it with the system C compiler at `-O3` and links it here. Run without it, this
//! bench says so and measures nothing. Before timing, both sides are evaluated on the same
//! inputs and must agree (relative 1e-10: the order of operations differs).
//!
//! CasADi's code comes in two variants: for the general vehicle, and with the structural
//! specialisation that `Vehicle` runs for REMUS (`SYMMETRIC_ZERO_PARAMETERS` folded in as
//! constant zeros, every other parameter a run-time input), the like-for-like baseline of the
//! checked `Vehicle::linearize`.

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

    /// Declares CasADi's generated entry points: `NAME` (evaluation) and `NAME_work` (sizes).
    macro_rules! casadi_functions {
        ($($eval:ident, $work:ident;)*) => {
            extern "C" {
                $(
                    fn $eval(
                        arg: *const *const f64,
                        res: *const *mut f64,
                        iw: *mut CasadiInt,
                        w: *mut f64,
                        mem: i32,
                    ) -> i32;
                    fn $work(
                        sz_arg: *mut CasadiInt,
                        sz_res: *mut CasadiInt,
                        sz_iw: *mut CasadiInt,
                        sz_w: *mut CasadiInt,
                    ) -> i32;
                )*
            }
        };
    }

    casadi_functions! {
        cas_precompute, cas_precompute_work;
        cas_rhs, cas_rhs_work;
        cas_rk4, cas_rk4_work;
        cas_jac, cas_jac_work;
        cas_sym_precompute, cas_sym_precompute_work;
        cas_sym_rhs, cas_sym_rhs_work;
        cas_sym_rk4, cas_sym_rk4_work;
        cas_sym_jac, cas_sym_jac_work;
    }

    extern "C" {
        fn prestero_casadi_casadi_int_size() -> i32;
        /// CasADi's sparsity of output `i`: rows, columns, column starts, row indices.
        fn cas_sym_precompute_sparsity_out(i: CasadiInt) -> *const CasadiInt;
        /// The parameters folded into the `cas_sym_*` functions, comma-separated.
        fn cas_sym_zero_parameters() -> *const std::ffi::c_char;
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

    /// One CasADi variant: its `M⁻¹` (in the variant's own layout, computed once by its
    /// `precompute`) and its three functions of the state.
    struct Variant {
        minv: Vec<f64>,
        rhs: Casadi,
        rk4: Casadi,
        jac: Casadi,
    }

    type Jacobian = ([f64; 12], [f64; 144], [f64; 36]);
    /// The full parameter vector: both variants read it (the symmetric one not its folded
    /// entries).
    type Params = [f64; model::N_PARAMETERS];

    impl Variant {
        fn general(p: &Params) -> Self {
            let mut minv = vec![0.0; 36];
            Casadi::new(cas_precompute, cas_precompute_work)
                .call(&[p.as_ptr()], &[minv.as_mut_ptr()]);
            Self {
                minv,
                rhs: Casadi::new(cas_rhs, cas_rhs_work),
                rk4: Casadi::new(cas_rk4, cas_rk4_work),
                jac: Casadi::new(cas_jac, cas_jac_work),
            }
        }

        fn symmetric(p: &Params) -> Self {
            // SAFETY: CasADi's sparsity of the 6x6 `M⁻¹`: [rows, columns, 1] when dense, else
            // [rows, columns, 7 column starts from 0, row indices] (the number of non-zeros is
            // the last column start).
            let nnz = unsafe {
                let sp = cas_sym_precompute_sparsity_out(0);
                assert_eq!((*sp, *sp.add(1)), (6, 6), "M⁻¹ is 6x6");
                if *sp.add(2) == 1 {
                    36
                } else {
                    *sp.add(2 + 6) as usize
                }
            };
            assert!(nnz <= 36, "M⁻¹ has {nnz} non-zeros");
            let mut minv = vec![0.0; nnz];
            Casadi::new(cas_sym_precompute, cas_sym_precompute_work)
                .call(&[p.as_ptr()], &[minv.as_mut_ptr()]);
            Self {
                minv,
                rhs: Casadi::new(cas_sym_rhs, cas_sym_rhs_work),
                rk4: Casadi::new(cas_sym_rk4, cas_sym_rk4_work),
                jac: Casadi::new(cas_sym_jac, cas_sym_jac_work),
            }
        }

        #[inline(always)]
        fn rhs(&mut self, x: &[f64; 12], u: &[f64; 3], cur: &[f64; 3], p: &Params) -> [f64; 12] {
            let mut dx = [0.0; 12];
            let args = [
                x.as_ptr(),
                u.as_ptr(),
                cur.as_ptr(),
                p.as_ptr(),
                self.minv.as_ptr(),
            ];
            self.rhs.call(&args, &[dx.as_mut_ptr()]);
            dx
        }

        #[inline(always)]
        fn rk4(
            &mut self,
            x: &[f64; 12],
            u: &[f64; 3],
            cur: &[f64; 3],
            p: &Params,
            h: &f64,
        ) -> [f64; 12] {
            let mut out = [0.0; 12];
            let args = [
                x.as_ptr(),
                u.as_ptr(),
                cur.as_ptr(),
                p.as_ptr(),
                self.minv.as_ptr(),
                h,
            ];
            self.rk4.call(&args, &[out.as_mut_ptr()]);
            out
        }

        #[inline(always)]
        fn jac(&mut self, x: &[f64; 12], u: &[f64; 3], cur: &[f64; 3], p: &Params) -> Jacobian {
            let (mut dx, mut fx, mut fu) = ([0.0; 12], [0.0; 144], [0.0; 36]);
            let args = [
                x.as_ptr(),
                u.as_ptr(),
                cur.as_ptr(),
                p.as_ptr(),
                self.minv.as_ptr(),
            ];
            self.jac
                .call(&args, &[dx.as_mut_ptr(), fx.as_mut_ptr(), fu.as_mut_ptr()]);
            (dx, fx, fu)
        }
    }

    /// CasADi's Jacobians in our (row-major) layout.
    fn row_major((dx, fx, fu): Jacobian) -> (Vec<f64>, Vec<f64>, Vec<f64>) {
        (dx.to_vec(), transpose(&fx, 12, 12), transpose(&fu, 12, 3))
    }

    /// The folded parameters of the `cas_sym_*` functions are ours, exactly: the names match
    /// `SYMMETRIC_ZERO_PARAMETERS`, and changing one parameter changes the symmetric Jacobian
    /// if and only if it is not among them (a folded one is a constant in CasADi's graph).
    fn check_symmetric_folding(p: &Params) {
        // SAFETY: a NUL-terminated string literal of the linked library.
        let folded = unsafe { std::ffi::CStr::from_ptr(cas_sym_zero_parameters()) };
        let folded: Vec<&str> = folded.to_str().unwrap().split(',').collect();
        assert_eq!(
            folded,
            model::generated::SYMMETRIC_ZERO_PARAMETERS,
            "CasADi's symmetric variant folds other parameters than ours"
        );
        let (x, u, cur) = inputs();
        let base = Variant::symmetric(p).jac(&x, &u, &cur, p);
        for (i, info) in model::PARAMETERS.iter().enumerate() {
            let mut q = *p;
            q[i] += 1e-3 * (1.0 + q[i].abs());
            let changed = Variant::symmetric(&q).jac(&x, &u, &cur, &q) != base;
            assert_eq!(
                changed,
                !folded.contains(&info.name),
                "parameter {}: the symmetric CasADi Jacobian {} when it changes",
                info.name,
                if changed { "changes" } else { "stays" }
            );
        }
    }

    /// `Vehicle::linearize_into` as a function of its own, so that callgrind counts it by name
    /// (it is `#[inline]`, and would otherwise dissolve into the loop that counts it).
    #[inline(never)]
    fn linearize_into_counted(
        vehicle: &Vehicle,
        x: &[f64; 12],
        u: &[f64; 3],
        cur: &[f64; 3],
        into: &mut model::physics::Linearization,
    ) {
        vehicle.linearize_into(x, u, cur, into).unwrap();
    }

    pub fn benches(c: &mut Criterion) {
        // SAFETY: a constant query of the linked library.
        let int_size = unsafe { prestero_casadi_casadi_int_size() };
        assert_eq!(int_size, 8, "CasADi's casadi_int must be 64-bit");
        let params = VehicleParams::remus100();
        let p = params.to_array();
        let vehicle = Vehicle::new(params).unwrap();
        assert!(
            vehicle.uses_symmetric_rhs(),
            "REMUS should run our symmetric specialisation"
        );
        let (x, u, cur) = inputs();
        let h = 0.02;

        let mut general = Variant::general(&p);
        let mut symmetric = Variant::symmetric(&p);
        check_symmetric_folding(&p);

        // Same numbers first: both CasADi variants against ours (and so against each other).
        let lin = vehicle.linearize(&x, &u, &cur).unwrap();
        let ours_jac = (lin.dx.to_vec(), lin.dfdx.to_vec(), lin.dfdu.to_vec());
        let pc_sym = model::generated::rhs_jacobian_symmetric_precompute(&p);
        let (mut sdx, mut sfx, mut sfu) = ([0.0; 12], [0.0; 144], [0.0; 36]);
        model::generated::rhs_jacobian_symmetric(
            &x, &u, &cur, &pc_sym, &mut sdx, &mut sfx, &mut sfu,
        );
        for (name, cas) in [("general", &mut general), ("symmetric", &mut symmetric)] {
            assert_close(
                &format!("{name} rhs"),
                &vehicle.rhs(&x, &u, &cur).unwrap(),
                &cas.rhs(&x, &u, &cur, &p),
            );
            assert_close(
                &format!("{name} rk4"),
                &vehicle.rk4_step(&x, &u, &cur, h).unwrap(),
                &cas.rk4(&x, &u, &cur, &p, &h),
            );
            let (jdx, jfx, jfu) = row_major(cas.jac(&x, &u, &cur, &p));
            assert_close(&format!("{name} jacobian dx"), &ours_jac.0, &jdx);
            assert_close(&format!("{name} dfdx"), &ours_jac.1, &jfx);
            assert_close(&format!("{name} dfdu"), &ours_jac.2, &jfu);
            assert_close(&format!("{name}: ours symmetric dfdx"), &sfx, &jfx);
            assert_close(&format!("{name}: ours symmetric dfdu"), &sfu, &jfu);
        }
        println!(
            "CasADi baseline (general and symmetric): rhs, RK4 step and Jacobians agree with \
             ours (rel. 1e-10)"
        );

        if let Some(n) = std::env::var("CASADI_BENCH_CALLS")
            .ok()
            .and_then(|n| n.parse().ok())
        {
            // For instruction counts (callgrind): each function exactly `n` times, no criterion.
            let mut into = vehicle.linearize(&x, &u, &cur).unwrap();
            for _ in 0..n {
                black_box(general.rhs(black_box(&x), &u, &cur, &p));
                black_box(symmetric.rhs(black_box(&x), &u, &cur, &p));
                black_box(vehicle.rhs(black_box(&x), &u, &cur).unwrap());
                black_box(general.rk4(black_box(&x), &u, &cur, &p, &h));
                black_box(symmetric.rk4(black_box(&x), &u, &cur, &p, &h));
                black_box(vehicle.rk4_step(black_box(&x), &u, &cur, h).unwrap());
                black_box(general.jac(black_box(&x), &u, &cur, &p));
                black_box(symmetric.jac(black_box(&x), &u, &cur, &p));
                black_box(vehicle.linearize(black_box(&x), &u, &cur).unwrap());
                linearize_into_counted(&vehicle, black_box(&x), &u, &cur, &mut into);
                black_box(&into);
                let (mut dx, mut fx, mut fu) = ([0.0; 12], [0.0; 144], [0.0; 36]);
                model::generated::rhs_jacobian_symmetric(
                    black_box(&x),
                    &u,
                    &cur,
                    &pc_sym,
                    &mut dx,
                    &mut fx,
                    &mut fu,
                );
                black_box((dx, fx, fu));
            }
            println!("CasADi baseline: each function called {n} times (CASADI_BENCH_CALLS)");
            return;
        }

        let pc_general = model::generated::rhs_precompute(&p);
        let pc_jacobian = model::generated::rhs_jacobian_precompute(&p);

        let mut g = c.benchmark_group("casadi_rhs");
        g.bench_function("casadi", |b| {
            b.iter(|| general.rhs(black_box(&x), black_box(&u), black_box(&cur), &p))
        });
        g.bench_function("casadi_symmetric", |b| {
            b.iter(|| symmetric.rhs(black_box(&x), black_box(&u), black_box(&cur), &p))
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
            b.iter(|| general.rk4(black_box(&x), black_box(&u), black_box(&cur), &p, &h))
        });
        g.bench_function("casadi_symmetric", |b| {
            b.iter(|| symmetric.rk4(black_box(&x), black_box(&u), black_box(&cur), &p, &h))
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
            b.iter(|| general.jac(black_box(&x), black_box(&u), black_box(&cur), &p))
        });
        g.bench_function("casadi_symmetric", |b| {
            b.iter(|| symmetric.jac(black_box(&x), black_box(&u), black_box(&cur), &p))
        });
        g.bench_function("ours_checked", |b| {
            b.iter(|| {
                vehicle
                    .linearize(black_box(&x), black_box(&u), black_box(&cur))
                    .unwrap()
            })
        });
        // The same checks into the caller's buffer, as CasADi's functions write theirs.
        let mut into = vehicle.linearize(&x, &u, &cur).unwrap();
        g.bench_function("ours_checked_into", |b| {
            b.iter(|| {
                vehicle
                    .linearize_into(black_box(&x), black_box(&u), black_box(&cur), &mut into)
                    .unwrap();
                black_box(&into);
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
