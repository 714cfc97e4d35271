//! The ocean current over time, as a table: what a mission's time-varying current is
//! (`control::mission` flies it, a master drives it into the plant unit's `current_*` inputs),
//! and what the plant unit's `current_schedule` parameter holds, in its text form
//! [`CurrentProfile::to_text`] / [`CurrentProfile::parse`].

use crate::physics::Current;

/// The ocean current over time (NED, m/s): a piecewise-linear table of `(time s, current)`
/// points, held at the first value before the first time and at the last after the last. The
/// loop holds the value at each communication point `t_k` over `[t_k, t_k + h]`, as a master
/// that sets the plant's `current_*` inputs at every communication point does. A one-point
/// table is a constant current: [`CurrentProfile::at`] returns that value exactly, so a
/// constant profile flies bit for bit as a constant `current` (the mission loop's `MissionConfig::current`) does.
#[derive(Debug, Clone, PartialEq)]
pub struct CurrentProfile {
    points: Vec<(f64, Current)>,
}

impl CurrentProfile {
    /// The same current at all times.
    pub fn constant(current: Current) -> Self {
        Self {
            points: vec![(0.0, current)],
        }
    }

    /// A table of `(time s, NED current m/s)`: at least one point, every number finite, times
    /// strictly increasing.
    pub fn new(points: Vec<(f64, Current)>) -> Result<Self, String> {
        if points.is_empty() {
            return Err("a current profile needs at least one point".into());
        }
        for (i, (t, c)) in points.iter().enumerate() {
            if !(t.is_finite() && c.iter().all(|v| v.is_finite())) {
                return Err(format!(
                    "current profile point {i} is not finite: {t} s, {c:?}"
                ));
            }
        }
        for (i, w) in points.windows(2).enumerate() {
            if w[1].0 <= w[0].0 {
                return Err(format!(
                    "current profile times must increase: point {} at {} s follows {} s",
                    i + 1,
                    w[1].0,
                    w[0].0
                ));
            }
        }
        Ok(Self { points })
    }

    pub fn points(&self) -> &[(f64, Current)] {
        &self.points
    }

    /// Whether the table has one value at all times.
    pub fn is_constant(&self) -> bool {
        self.points.iter().all(|(_, c)| *c == self.points[0].1)
    }

    /// The current at time `t` (s), linear between the table's points.
    pub fn at(&self, t: f64) -> Current {
        let p = &self.points;
        // First point after t: everything before it is at or before t.
        let i = p.partition_point(|(time, _)| *time <= t);
        if i == 0 {
            return p[0].1;
        }
        if i == p.len() {
            return p[p.len() - 1].1;
        }
        let ((t0, c0), (t1, c1)) = (p[i - 1], p[i]);
        let s = (t - t0) / (t1 - t0);
        std::array::from_fn(|k| c0[k] + s * (c1[k] - c0[k]))
    }
}

impl CurrentProfile {
    /// The text form, `"t,north,east,down;t,north,east,down;…"` (s, m/s; numbers in Rust's
    /// shortest round-trip form, so [`CurrentProfile::parse`] gives back the same table bit for
    /// bit).
    pub fn to_text(&self) -> String {
        self.points
            .iter()
            .map(|(t, c)| format!("{t},{},{},{}", c[0], c[1], c[2]))
            .collect::<Vec<_>>()
            .join(";")
    }

    /// Reads [`CurrentProfile::to_text`]'s form (whitespace around numbers and a trailing `;`
    /// allowed); the table's rules are [`CurrentProfile::new`]'s.
    pub fn parse(text: &str) -> Result<Self, String> {
        let mut points = Vec::new();
        for (i, point) in text.split(';').enumerate() {
            if point.trim().is_empty() {
                continue;
            }
            let numbers: Vec<&str> = point.split(',').map(str::trim).collect();
            let [t, n, e, d] = numbers[..] else {
                return Err(format!(
                    "current schedule point {i} `{point}`: give t,north,east,down (4 numbers)"
                ));
            };
            let num = |s: &str| {
                s.parse::<f64>()
                    .map_err(|e| format!("current schedule point {i}: `{s}`: {e}"))
            };
            points.push((num(t)?, [num(n)?, num(e)?, num(d)?]));
        }
        Self::new(points)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_text_form_round_trips_bit_for_bit_and_bad_text_is_refused() {
        let p = CurrentProfile::new(vec![
            (0.0, [-0.1f64.sqrt(), 1.0 / 3.0, 0.1]),
            (500.5, [1e-300, -0.0, 2.0]),
            (1e9, [0.0, 0.0, 0.0]),
        ])
        .unwrap();
        let text = p.to_text();
        let back = CurrentProfile::parse(&text).unwrap();
        let bits = |p: &CurrentProfile| -> Vec<u64> {
            p.points()
                .iter()
                .flat_map(|(t, c)| [t.to_bits(), c[0].to_bits(), c[1].to_bits(), c[2].to_bits()])
                .collect()
        };
        assert_eq!(bits(&back), bits(&p));
        assert_eq!(
            CurrentProfile::parse(" 0, 1, 2, 3 ; 10,4,5,6;")
                .unwrap()
                .at(5.0),
            [2.5, 3.5, 4.5]
        );
        for bad in [
            "",
            ";",
            "0,1,2",
            "0,1,2,3,4",
            "0,1,x,3",
            "1,0,0,0;0,0,0,0",
            "0,nan,0,0",
        ] {
            assert!(CurrentProfile::parse(bad).is_err(), "{bad}");
        }
    }
}
