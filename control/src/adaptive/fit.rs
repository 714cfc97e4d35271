//! The composite fit's numeric kernels: where the Gram matrix `G` can be non-zero and the order
//! it is stored in ([`GramPlan`]), its forgetting update with `c = ∫Wᵀy`, and the
//! Jacobi-preconditioned gradient `(G φ − c)_i / max(G_ii, ρ ḡ)`. How `W` and `y` are formed
//! is [`super::Hold`]'s; these take them as given.

use super::*;
/// Where the composite fit's `W` and `G` can be non-zero, and the order `G` is stored in.
///
/// The generated regressor's structural zeros (`ACTUATED_REGRESSOR_PATTERN`) are zero in
/// every row of `W` they are in (the filters start at zero and only ever add regressor
/// values), so `G_ij` is zero wherever no row can be non-zero in both columns `i` and `j`
/// (along-track-only drag and lift against the moment coefficients: a quarter of `G`). The
/// columns of `φ` are stored grouped by the rows they can be non-zero in (their "row mask":
/// along-track only, all three rows, pitch and yaw, yaw only), so that in each row of `G` the
/// entries from the diagonal on that can be non-zero are one contiguous run: only those runs of
/// the upper triangle are updated, and `G φ` is formed from the entries that can be non-zero.
/// Each number is computed as the dense computation does (the left-out terms are exact zeros),
/// so the law's results are the same to the bit.
pub(super) struct GramPlan {
    /// The columns of `φ` in storage order.
    pub(super) order: [usize; N_COMPOSITE],
    /// Storage position of each column of `φ`.
    pub(super) position: [usize; N_COMPOSITE],
    /// For each storage row, the end of its run (the run starts at the diagonal; an empty run
    /// for a column in no row of `W`).
    end: [usize; N_COMPOSITE],
    /// For each column `i` of `φ`, the columns `j` with `G_ij` possibly non-zero (ascending),
    /// where `G_ij` is stored, and how many.
    columns: [[u8; N_COMPOSITE]; N_COMPOSITE],
    storage: [[u16; N_COMPOSITE]; N_COMPOSITE],
    n_columns: [u8; N_COMPOSITE],
}

/// Bit `r` set: row `r` of `W` may be non-zero in column `i` of `φ` (the input gains in every
/// row, the buoyancy error in the along-track row).
pub(super) const fn row_mask(i: usize) -> u8 {
    if i < N_ADAPTIVE {
        let mut mask = 0;
        let mut r = 0;
        while r < 3 {
            if ACTUATED_REGRESSOR_PATTERN[r].as_bytes()[i] == b'x' {
                mask |= 1 << r;
            }
            r += 1;
        }
        mask
    } else if i < BUOYANCY {
        0b111
    } else {
        0b001
    }
}

impl GramPlan {
    /// The storage order of the row masks: each row's masks next to each other as far as three
    /// rows allow (the masks there are today, along-track only, all, pitch and yaw, and yaw
    /// only, come out as one run per row), and the columns in no row last.
    const MASK_ORDER: [u8; 8] = [0b001, 0b011, 0b101, 0b111, 0b110, 0b010, 0b100, 0];

    const fn new() -> Self {
        let mut order = [0; N_COMPOSITE];
        let mut position = [0; N_COMPOSITE];
        let mut k = 0;
        let mut m = 0;
        while m < 8 {
            let mut i = 0;
            while i < N_COMPOSITE {
                if row_mask(i) == Self::MASK_ORDER[m] {
                    order[k] = i;
                    position[i] = k;
                    k += 1;
                }
                i += 1;
            }
            m += 1;
        }
        // The run of a row ends after the last column it shares a row with (entries inside
        // the run that cannot be non-zero are computed as the exact zeros they are).
        let mut end = [0; N_COMPOSITE];
        let mut a = 0;
        while a < N_COMPOSITE {
            let mut b = a;
            while b < N_COMPOSITE {
                if row_mask(order[a]) & row_mask(order[b]) != 0 {
                    end[a] = b + 1;
                }
                b += 1;
            }
            a += 1;
        }
        let mut columns = [[0; N_COMPOSITE]; N_COMPOSITE];
        let mut storage = [[0; N_COMPOSITE]; N_COMPOSITE];
        let mut n_columns = [0; N_COMPOSITE];
        let mut i = 0;
        while i < N_COMPOSITE {
            let mut j = 0;
            while j < N_COMPOSITE {
                if row_mask(i) & row_mask(j) != 0 {
                    let (a, b) = (position[i], position[j]);
                    let (a, b) = if a < b { (a, b) } else { (b, a) };
                    let k = n_columns[i] as usize;
                    columns[i][k] = j as u8;
                    storage[i][k] = (a * GRAM_STRIDE + b) as u16;
                    n_columns[i] += 1;
                }
                j += 1;
            }
            i += 1;
        }
        Self {
            order,
            position,
            end,
            columns,
            storage,
            n_columns,
        }
    }

    /// Whether `G_ij` (columns of `φ`) can be non-zero.
    pub(super) fn coupled(i: usize, j: usize) -> bool {
        row_mask(i) & row_mask(j) != 0
    }

    /// Index of `G_ij` (columns of `φ`) in the storage: its upper triangle in storage order.
    pub(super) fn index(&self, i: usize, j: usize) -> usize {
        let (a, b) = (self.position[i], self.position[j]);
        a.min(b) * GRAM_STRIDE + a.max(b)
    }

    /// `G ← forget G + h Wᵀ W` on the runs (`w` in storage order): each entry as the dense
    /// update computes it (`forget G_ij + h Σ_r w_ri w_rj`, the rows in order), so the same
    /// numbers.
    pub(super) fn update(
        &self,
        gram: &mut [f64; GRAM_STORE],
        w: &[[f64; N_COMPOSITE]; 3],
        forget: f64,
        h: f64,
    ) {
        let (n, s) = (N_COMPOSITE, GRAM_STRIDE);
        let [w0, w1, w2] = w;
        for i in 0..n {
            let end = self.end[i];
            if end <= i {
                continue;
            }
            let row = &mut gram[i * s + i..i * s + end];
            let len = row.len();
            let (a0, a1, a2) = (w0[i], w1[i], w2[i]);
            let (w0, w1, w2) = (&w0[i..i + len], &w1[i..i + len], &w2[i..i + len]);
            for k in 0..len {
                row[k] = forget * row[k] + h * (a0 * w0[k] + a1 * w1[k] + a2 * w2[k]);
            }
        }
    }

    /// `(G φ)_i` (columns of `φ`, `phi` in that order): the dense row sum in column order with
    /// the structural zeros left out (each an exact zero there), so the same number.
    pub(super) fn product_row(&self, gram: &[f64; GRAM_STORE], phi: &[f64; 32], i: usize) -> f64 {
        let n = usize::from(self.n_columns[i]);
        let (columns, at) = (&self.columns[i][..n], &self.storage[i][..n]);
        let mut sum = -0.0;
        // The masks change no index (all are in range by construction); they let the
        // compiler drop the bounds checks of this loop. Two slices of one length zipped, not
        // `take` on the zip (which was left an iterator chain in some builds).
        for (&j, &k) in columns.iter().zip(at) {
            sum += gram[usize::from(k) & (GRAM_STORE - 1)] * phi[usize::from(j) & 31];
        }
        sum
    }
}

/// Row stride and size of `G`'s storage (rows padded to a power of two).
pub(super) const GRAM_STRIDE: usize = 32;
pub(super) const GRAM_STORE: usize = GRAM_STRIDE * GRAM_STRIDE;
const _: () = assert!(N_COMPOSITE <= GRAM_STRIDE);

/// The storage order of `G` (see [`GramPlan`]).
pub(super) static PLAN: GramPlan = GramPlan::new();

/// `c ← forget c + h Wᵀ y` and `G ← forget G + h Wᵀ W` (`w` in [`GramPlan`]'s storage order,
/// `c` in the order of `φ`).
// Inlined into the composite update (as a call it cost ~500 instructions per step more).
#[inline(always)]
pub(super) fn accumulate(
    gram: &mut [f64; GRAM_STORE],
    cross: &mut [f64; N_COMPOSITE],
    w: &[[f64; N_COMPOSITE]; 3],
    y: &[f64; 3],
    forget: f64,
    h: f64,
) {
    for (k, &i) in PLAN.order.iter().enumerate() {
        let wi = [w[0][k], w[1][k], w[2][k]];
        cross[i] = forget * cross[i] + h * (wi[0] * y[0] + wi[1] * y[1] + wi[2] * y[2]);
    }
    PLAN.update(gram, w, forget, h);
}

/// The Jacobi-preconditioned gradient `φ̇_i = −γ_c (G φ − c)_i / max(G_ii, ρ ḡ)` (`ḡ` the mean
/// of `G`'s diagonal, `ρ` = `floor`; `phi` padded with zeros to the product's index range).
// Inlined into the composite update. How cheap its products are depends on what else the
// caller inlines: 4.7 instructions a product in one build (the loops unrolled over the
// constant plan), 10–12 in another (BENCHMARKS.md, law 4's per-output cost).
#[inline(always)]
pub(super) fn preconditioned_rate(
    gram: &[f64; GRAM_STORE],
    cross: &[f64; N_COMPOSITE],
    phi: &[f64; 32],
    gamma: f64,
    floor: f64,
) -> [f64; N_COMPOSITE] {
    let n = N_COMPOSITE;
    let at = &PLAN.position;
    let diagonal = |i: usize| gram[at[i] * (GRAM_STRIDE + 1)];
    let trace: f64 = (0..n).map(diagonal).sum();
    let floor = floor * trace / n as f64 + f64::MIN_POSITIVE;
    // A plain loop, not `array::from_fn`: its closure was left out of line in some builds
    // (~9,000 instructions per step more), depending on what else the caller inlined.
    let mut rate = [0.0; N_COMPOSITE];
    for (i, r) in rate.iter_mut().enumerate() {
        let residual = PLAN.product_row(gram, phi, i) - cross[i];
        *r = -gamma * residual / diagonal(i).max(floor);
    }
    rate
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The Gram matrix updated and multiplied on the entries that can be non-zero equals the
    /// dense computation to the bit, for random rows `W` with the regressor's structural zeros
    /// (and random `G` there), over many steps; its saved upper triangle restores it.
    #[test]
    fn sparse_gram_equals_the_dense_one_bit_for_bit() {
        use rand::{Rng, SeedableRng};
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(23);
        let n = N_COMPOSITE;
        let mut hold = Hold::new(&HoldParams::DEFAULT);
        let mut dense = vec![0.0; n * n];
        let (forget, h) = ((-0.02f64 / 20.0).exp(), 0.02);
        let mut coupled = 0;
        for step in 0..200 {
            // Rows of W in the order of φ, zero where the mask says so.
            let w: [[f64; N_COMPOSITE]; 3] = std::array::from_fn(|r| {
                std::array::from_fn(|i| {
                    if row_mask(i) & (1 << r) != 0 {
                        rng.gen_range(-3.0..3.0)
                    } else {
                        0.0
                    }
                })
            });
            for i in 0..n {
                for j in 0..n {
                    let sum = w[0][i] * w[0][j] + w[1][i] * w[1][j] + w[2][i] * w[2][j];
                    dense[i * n + j] = forget * dense[i * n + j] + h * sum;
                }
            }
            let stored: [[f64; N_COMPOSITE]; 3] =
                std::array::from_fn(|r| std::array::from_fn(|k| w[r][PLAN.order[k]]));
            PLAN.update(&mut hold.gram, &stored, forget, h);
            let g = hold.gram();
            for k in 0..n * n {
                assert_eq!(g[k].to_bits(), dense[k].to_bits(), "step {step}, entry {k}");
            }
            let phi: [f64; 32] =
                std::array::from_fn(|i| if i < n { rng.gen_range(-2.0..2.0) } else { 0.0 });
            for i in 0..n {
                let want: f64 = (0..n).map(|j| dense[i * n + j] * phi[j]).sum();
                let got = PLAN.product_row(&hold.gram, &phi, i);
                assert_eq!(got.to_bits(), want.to_bits(), "step {step}, (G φ)_{i}");
            }
            coupled = (0..n * n).filter(|&k| dense[k] != 0.0).count();
        }
        // The structural zeros are there (else this checks nothing sparse) and the rest fills.
        assert!(
            coupled < n * n && coupled > n * n / 2,
            "{coupled} non-zero entries"
        );
        // Saved and restored through the dynamic state (the upper triangle in φ's order).
        let mut v = Vec::new();
        hold.dynamic_state(&mut v);
        let mut back = Hold::new(&HoldParams::DEFAULT);
        back.set_dynamic_state(&HoldParams::DEFAULT, &v);
        assert_eq!(back.gram(), hold.gram());
    }
}
