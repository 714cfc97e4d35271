//! `model::trig` against the platform's `f64` methods (the reference): at most 1 ULP apart at
//! millions of points over the ranges the vehicle and the path use (roll and pitch within ±π/2,
//! unwrapped headings, LOS ratios) and far beyond, near the multiples of π/2 where the argument
//! reduction cancels, and with the special values' behaviour kept (±0 with their sign,
//! subnormals, ±∞ and NaN).

use std::f64::consts::{FRAC_PI_2, PI};

use model::trig;

/// Distance in units in the last place: the number of doubles between `a` and `b` (0 for two
/// NaNs; infinite for a NaN and a number).
fn ulps(a: f64, b: f64) -> u64 {
    if a.is_nan() || b.is_nan() {
        return if a.is_nan() && b.is_nan() {
            0
        } else {
            u64::MAX
        };
    }
    // Doubles ordered as integers: negative ones mirrored below zero (−0 and +0 are 0 apart).
    let ordered = |x: f64| -> i128 {
        let bits = x.to_bits();
        if bits >> 63 == 1 {
            -i128::from(bits & !(1 << 63))
        } else {
            i128::from(bits)
        }
    };
    (ordered(a) - ordered(b)).unsigned_abs() as u64
}

/// A seeded xorshift generator of uniform doubles (fast in debug builds, unlike `rand`'s).
struct Uniform(u64);

impl Uniform {
    fn unit(&mut self) -> f64 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        (self.0 >> 11) as f64 / (1u64 << 53) as f64
    }
    fn within(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.unit()
    }
    /// A magnitude spread evenly over the binades `2^lo_exp ..= 2^hi_exp`, either sign.
    fn log_uniform(&mut self, lo_exp: f64, hi_exp: f64) -> f64 {
        let m = self.within(lo_exp, hi_exp).exp2();
        if self.unit() < 0.5 {
            -m
        } else {
            m
        }
    }
}

/// The largest distance seen and how many results were not bit-identical.
#[derive(Default)]
struct Tally {
    worst: u64,
    worst_at: f64,
    differ: usize,
    points: usize,
}

impl Tally {
    fn add(&mut self, x: f64, got: f64, want: f64) {
        let d = ulps(got, want);
        self.points += 1;
        if d > 0 {
            self.differ += 1;
        }
        if d > self.worst {
            self.worst = d;
            self.worst_at = x;
        }
    }
    fn check(&self, what: &str) {
        eprintln!(
            "{what}: {} results, {} differ from std, worst by {} ULP (at {:e})",
            self.points, self.differ, self.worst, self.worst_at
        );
        assert!(
            self.worst <= 1,
            "{what}: {} ULP from std at x = {:e} ({:?})",
            self.worst,
            self.worst_at,
            self.worst_at.to_bits()
        );
    }
}

fn sin_cos_at(t: &mut Tally, x: f64) {
    let (s, c) = trig::sin_cos(x);
    t.add(x, s, x.sin());
    t.add(x, c, x.cos());
}

#[test]
fn sin_cos_within_one_ulp_of_std() {
    let mut g = Uniform(0x9e37_79b9_7f4a_7c15);
    let mut attitude = Tally::default();
    let mut heading = Tally::default();
    let mut wide = Tally::default();
    let mut near_multiples = Tally::default();
    // Roll and pitch: the whole open range the state allows, and the small angles of cruise.
    for _ in 0..1_000_000 {
        sin_cos_at(&mut attitude, g.within(-FRAC_PI_2, FRAC_PI_2));
        sin_cos_at(&mut attitude, g.within(-0.3, 0.3));
    }
    // Unwrapped headings, many turns either way.
    for _ in 0..1_000_000 {
        sin_cos_at(&mut heading, g.within(-16.0 * PI, 16.0 * PI));
    }
    // Every binade from the subnormals to 2^1000 (the reduction's slow paths included).
    for _ in 0..1_000_000 {
        sin_cos_at(&mut wide, g.log_uniform(-1070.0, 1000.0));
        sin_cos_at(&mut wide, g.log_uniform(-30.0, 25.0));
    }
    // Doubles next to k π/2, where x − k π/2 cancels: the result must keep its relative accuracy.
    for k in -20_000i32..=20_000 {
        let centre = f64::from(k) * FRAC_PI_2;
        let mut x = centre;
        let mut y = centre;
        for _ in 0..8 {
            sin_cos_at(&mut near_multiples, x);
            sin_cos_at(&mut near_multiples, y);
            x = x.next_up();
            y = y.next_down();
        }
    }
    attitude.check("sin_cos, |x| <= pi/2");
    heading.check("sin_cos, |x| <= 16 pi");
    wide.check("sin_cos, 2^-1070 <= |x| <= 2^1000");
    near_multiples.check("sin_cos, next to k pi/2, |k| <= 20000");
    assert!(attitude.points + heading.points + wide.points >= 10_000_000);
}

#[test]
fn sin_cos_special_values_behave_as_std() {
    let mut cases = vec![
        0.0,
        -0.0,
        f64::from_bits(1),
        -f64::from_bits(1),
        f64::MIN_POSITIVE,
        -f64::MIN_POSITIVE,
        f64::MIN_POSITIVE.next_down(),
        1e-300,
        2.0f64.powi(-27),
        FRAC_PI_2,
        -FRAC_PI_2,
        PI,
        -PI,
        2.0 * PI,
        1e22,
        f64::MAX,
        -f64::MAX,
        f64::INFINITY,
        f64::NEG_INFINITY,
        f64::NAN,
        -f64::NAN,
    ];
    cases.extend((-8..=8).map(|k| f64::from(k) * std::f64::consts::FRAC_PI_4));
    for x in cases {
        let (s, c) = trig::sin_cos(x);
        for (what, got, want) in [("sin", s, x.sin()), ("cos", c, x.cos())] {
            assert!(
                ulps(got, want) <= 1,
                "{what}({x:e}) = {got:e}, std {want:e}"
            );
            assert_eq!(got.is_nan(), want.is_nan(), "{what}({x:e})");
            if got == 0.0 || x == 0.0 || x.is_subnormal() {
                // Zeros keep their sign; a subnormal's sine is itself (and its cosine 1).
                assert_eq!(
                    got.to_bits(),
                    want.to_bits(),
                    "{what}({x:e}): {got:e} vs {want:e}"
                );
            }
        }
        for (what, got, want) in [
            ("sin", trig::sin(x), x.sin()),
            ("cos", trig::cos(x), x.cos()),
            ("tan", trig::tan(x), x.tan()),
        ] {
            assert!(
                ulps(got, want) <= 1,
                "{what}({x:e}) = {got:e}, std {want:e}"
            );
        }
    }
    // The pair is the pair of the single functions.
    let mut g = Uniform(7);
    for _ in 0..10_000 {
        let x = g.within(-100.0, 100.0);
        let (s, c) = trig::sin_cos(x);
        assert_eq!(
            (s.to_bits(), c.to_bits()),
            (trig::sin(x).to_bits(), trig::cos(x).to_bits())
        );
    }
}

#[test]
fn tan_within_one_ulp_of_std() {
    let mut g = Uniform(0x2545_f491_4f6c_dd1d);
    let mut t = Tally::default();
    for _ in 0..500_000 {
        let x = g.within(-1.5, 1.5);
        t.add(x, trig::tan(x), x.tan());
        let x = g.log_uniform(-1070.0, 1000.0);
        t.add(x, trig::tan(x), x.tan());
    }
    t.check("tan");
}

#[test]
fn atan_within_one_ulp_of_std() {
    let mut g = Uniform(0xdead_beef_cafe_f00d);
    let mut los = Tally::default();
    let mut wide = Tally::default();
    // LOS and path-course ratios: error over lookahead, across over along.
    for _ in 0..1_000_000 {
        let x = g.within(-20.0, 20.0);
        los.add(x, trig::atan(x), x.atan());
    }
    for _ in 0..1_000_000 {
        let x = g.log_uniform(-1070.0, 1020.0);
        wide.add(x, trig::atan(x), x.atan());
    }
    los.check("atan, |x| <= 20");
    wide.check("atan, 2^-1070 <= |x| <= 2^1020");
    for x in [0.0, -0.0, f64::from_bits(1), -f64::from_bits(1), 1.0, -1.0] {
        assert_eq!(trig::atan(x).to_bits(), x.atan().to_bits(), "atan({x:e})");
    }
    assert_eq!(trig::atan(f64::INFINITY), FRAC_PI_2);
    assert_eq!(trig::atan(f64::NEG_INFINITY), -FRAC_PI_2);
    assert!(trig::atan(f64::NAN).is_nan());
}

#[test]
fn atan2_within_one_ulp_of_std() {
    let mut g = Uniform(0x0123_4567_89ab_cdef);
    let mut t = Tally::default();
    for _ in 0..500_000 {
        let (y, x) = (g.within(-2.0, 2.0), g.within(-2.0, 2.0));
        t.add(y, trig::atan2(y, x), y.atan2(x));
        let (y, x) = (
            g.log_uniform(-1000.0, 1000.0),
            g.log_uniform(-1000.0, 1000.0),
        );
        t.add(y, trig::atan2(y, x), y.atan2(x));
    }
    t.check("atan2");
    // Signed zeros and infinities pick the quadrant as std does.
    let specials = [
        0.0,
        -0.0,
        1.0,
        -1.0,
        f64::INFINITY,
        f64::NEG_INFINITY,
        f64::NAN,
    ];
    for y in specials {
        for x in specials {
            let (got, want) = (trig::atan2(y, x), y.atan2(x));
            assert!(
                got.to_bits() == want.to_bits() || (got.is_nan() && want.is_nan()),
                "atan2({y}, {x}) = {got}, std {want}"
            );
        }
    }
}
