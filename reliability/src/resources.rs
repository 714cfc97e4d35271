//! Concurrency and resources: many instances stepped from many threads must give exactly the
//! results of one at a time; instantiate/free cycles must not grow the process.

use std::time::Instant;

use crate::abi::{self, ERROR, OK};
use crate::master::{Master, Version};

/// A plant and a controller in closed loop, with per-pair parameters.
pub struct Pair {
    plant: Box<dyn Master>,
    controller: Box<dyn Master>,
    t: f64,
    /// Plant states after every step, then the last command.
    pub trace: Vec<f64>,
}

impl Pair {
    /// Pair number `k` (its own initial speed, heading, law and mission), FMI 2.
    pub fn new(k: usize) -> Pair {
        Pair::of_version(Version::Fmi2, k)
    }

    /// Pair number `k` through the units of FMI version `v`.
    pub fn of_version(v: Version, k: usize) -> Pair {
        let plant = v.instantiate(true, &format!("pair{k}-plant"));
        let controller = v.instantiate(false, &format!("pair{k}-controller"));
        let (p, c) = (&*plant, &*controller);
        let kf = k as f64;
        assert_eq!(
            plant.set_real(&[p.vr("u0"), p.vr("psi0")], &[0.5 + 0.03 * kf, 0.01 * kf]),
            OK
        );
        assert_eq!(
            controller.set_integer(&[c.vr("law")], &[1 + (k % 3) as i32]),
            OK
        );
        let wp = format!("0,0,5;{},{},{};300,60,10", 100 + k, 5 * (k % 7), 5 + k % 4);
        assert_eq!(
            controller.set_string(&[c.vr("waypoints")], &[wp.as_str()]),
            OK
        );
        assert_eq!(plant.initialize(), OK);
        assert_eq!(controller.initialize(), OK);
        Pair {
            plant,
            controller,
            t: 0.0,
            trace: Vec::new(),
        }
    }

    /// One closed-loop step of 0.02 s.
    pub fn step(&mut self) {
        let (p, c) = (&*self.plant, &*self.controller);
        let (s, x) = self.plant.outputs();
        assert_eq!(s, OK);
        let inputs: Vec<u32> = (1..=12).collect();
        assert_eq!(self.controller.set_real(&inputs, &x), OK);
        let (s, u) =
            self.controller
                .get_real(&[c.vr("thrust"), c.vr("stern_plane"), c.vr("rudder")]);
        assert_eq!(s, OK, "{:?}", self.controller.records());
        assert_eq!(
            self.plant
                .set_real(&[p.vr("thrust"), p.vr("stern_plane"), p.vr("rudder")], &u),
            OK
        );
        assert_eq!(self.plant.do_step(self.t, 0.02), OK);
        assert_eq!(self.controller.do_step(self.t, 0.02), OK);
        self.t += 0.02;
        self.trace.extend(x);
        self.trace.extend(u);
    }
}

/// Outcome of [`concurrency`].
#[derive(Clone, Debug)]
pub struct ConcurrencyReport {
    /// Instances stepped (two per pair).
    pub instances: usize,
    /// Threads stepping them.
    pub threads: usize,
    /// Steps per pair.
    pub steps: usize,
    /// Instantiate/free cycles of the churn thread running beside them.
    pub churn_cycles: usize,
    /// Pairs whose threaded trajectory differs (in any bit) from the sequential one.
    pub differing_pairs: usize,
    /// Seconds, sequential and threaded.
    pub seconds: (f64, f64),
}

/// `pairs` closed loops (2 instances each) run one at a time, then again from `threads`
/// threads (pair k on thread k mod threads, each thread stepping its pairs in turn), while one
/// more thread instantiates, errs and frees instances of both units; the trajectories must
/// be bit-identical.
pub fn concurrency(pairs: usize, threads: usize, steps: usize) -> ConcurrencyReport {
    concurrency_of(Version::Fmi2, pairs, threads, steps)
}

/// [`concurrency`] through the units of FMI version `v`.
pub fn concurrency_of(v: Version, pairs: usize, threads: usize, steps: usize) -> ConcurrencyReport {
    let t0 = Instant::now();
    let sequential: Vec<Vec<f64>> = (0..pairs)
        .map(|k| {
            let mut p = Pair::of_version(v, k);
            for _ in 0..steps {
                p.step();
            }
            p.trace
        })
        .collect();
    let t_seq = t0.elapsed().as_secs_f64();
    let t1 = Instant::now();
    // Plain spawned threads (no `thread::scope`, which registers the main thread's handle with
    // std and shows up in valgrind as a "possibly lost" block of std's, not of the units).
    let stop = std::sync::Arc::new(std::sync::atomic::AtomicBool::new(false));
    let handles: Vec<_> = (0..threads)
        .map(|th| {
            std::thread::spawn(move || {
                let mut mine: Vec<(usize, Pair)> = (th..pairs)
                    .step_by(threads)
                    .map(|k| (k, Pair::of_version(v, k)))
                    .collect();
                for _ in 0..steps {
                    for (_, p) in mine.iter_mut() {
                        p.step();
                    }
                }
                mine.into_iter()
                    .map(|(k, p)| (k, p.trace))
                    .collect::<Vec<_>>()
            })
        })
        .collect();
    let churn = {
        let stop = stop.clone();
        std::thread::spawn(move || {
            let mut n = 0;
            while !stop.load(std::sync::atomic::Ordering::Relaxed) {
                for plant in [true, false] {
                    let i = v.instantiate(plant, "churn");
                    assert_eq!(i.do_step(0.0, 0.02), ERROR);
                    drop(i);
                }
                n += 1;
            }
            n
        })
    };
    let mut threaded = vec![Vec::new(); pairs];
    for h in handles {
        for (k, trace) in h.join().unwrap_or_default() {
            threaded[k] = trace;
        }
    }
    stop.store(true, std::sync::atomic::Ordering::Relaxed);
    let churn = churn.join().unwrap_or(0);
    let t_thr = t1.elapsed().as_secs_f64();
    let differing = sequential
        .iter()
        .zip(&threaded)
        .filter(|(a, b)| {
            a.len() != b.len()
                || a.iter()
                    .zip(b.iter())
                    .any(|(x, y)| x.to_bits() != y.to_bits())
        })
        .count();
    ConcurrencyReport {
        instances: 2 * pairs,
        threads,
        steps,
        churn_cycles: churn,
        differing_pairs: differing,
        seconds: (t_seq, t_thr),
    }
}

/// Resident set size of this process, in kB (`VmRSS` of `/proc/self/status`).
pub fn rss_kb() -> u64 {
    std::fs::read_to_string("/proc/self/status")
        .ok()
        .and_then(|s| {
            s.lines()
                .find(|l| l.starts_with("VmRSS:"))
                .and_then(|l| l.split_whitespace().nth(1))
                .and_then(|v| v.parse().ok())
        })
        .unwrap_or(0)
}

/// One full life of one instance of each unit: instantiate, initialize, step, save/restore/free
/// an FMU state (and serialize it, for the plant), one illegal call (an error message), set a
/// waypoint string, terminate, free.
pub fn one_cycle(k: usize) {
    for u in abi::all_units() {
        let i = u.instantiate(&format!("cycle{k}"));
        if u.id == abi::CONTROLLER {
            assert_eq!(
                i.set_string(&[u.vr("waypoints")], &["0,0,5;80,10,6;200,0,8"]),
                OK
            );
        }
        assert_eq!(i.initialize(), OK);
        assert_eq!(i.do_step(0.0, 0.02), OK);
        let (s, mut st) = i.get_fmu_state();
        assert_eq!(s, OK);
        assert_eq!(i.do_step(0.02, 0.02), OK);
        assert_eq!(i.set_fmu_state(st), OK);
        if u.id == abi::PLANT {
            let (s, bytes) = i.serialize(st);
            assert_eq!(s, OK);
            let (s, mut st2) = i.deserialize(&bytes);
            assert_eq!(s, OK);
            assert_eq!(i.free_fmu_state(&mut st2), OK);
        }
        assert_eq!(i.free_fmu_state(&mut st), OK);
        let (s, _) = i.get_string(&[u.unknown_vr()]);
        assert_eq!(s, ERROR);
        assert_eq!(i.reset(), OK);
        assert_eq!(i.initialize(), OK);
        assert_eq!(i.terminate(), OK);
        drop(i);
    }
}

/// Outcome of [`cycles`].
#[derive(Clone, Debug)]
pub struct CycleReport {
    /// Cycles measured (after the warm-up).
    pub cycles: usize,
    /// RSS after the warm-up, kB.
    pub rss_before_kb: u64,
    /// RSS at the end, kB.
    pub rss_after_kb: u64,
    /// Seconds for the measured cycles.
    pub seconds: f64,
}

/// `warmup` cycles, then RSS, then `n` cycles, then RSS.
pub fn cycles(warmup: usize, n: usize) -> CycleReport {
    for k in 0..warmup {
        one_cycle(k);
    }
    let before = rss_kb();
    let t = Instant::now();
    for k in 0..n {
        one_cycle(k);
    }
    CycleReport {
        cycles: n,
        rss_before_kb: before,
        rss_after_kb: rss_kb(),
        seconds: t.elapsed().as_secs_f64(),
    }
}
