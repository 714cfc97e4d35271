//! The Real requests an instance has resolved, kept for the next identical one.
//!
//! A master's step loop sends the same value-reference array every step (the runner, for one,
//! builds its calls once). Checking each reference of it costs an index lookup, the type and
//! phase bits and the bank bounds, per value and per call. [`RequestCache`] remembers, for the
//! last few requests whose every value went through the banks of [`CoSimModel::direct_real`]
//! (`Instance::read_direct` / `write_direct` copied them all), the references and where their
//! values are; an identical request (the same references in the same order, and for a set
//! the same set phase) is then one comparison of the arrays and a plain copy.
//!
//! Why that is as safe as the full path: what a reference resolves to (its table entry, its
//! type and phase bits, its bank and element) is fixed for the model type
//! ([`CoSimModel::direct_real`] is asked once per instance, the `VrIndex` never changes); the
//! one thing that varies, the set phase, is part of the key. What varies from call to call is
//! checked on every hit, as on the full path: each bank's current length (an empty bank, such
//! as outputs not computed yet, sends the call down the full path) and, for a set, that every
//! value is finite (else the full path stores the values before the first non-finite one and
//! reports that one with the model's message). So a hit does exactly what the full path
//! would, and anything else — other references, another length, another phase, an empty bank,
//! a non-finite value — is the full path with its checks and messages.
//!
//! [`CoSimModel::direct_real`]: crate::model::CoSimModel::direct_real

use crate::variables::ValueReference;

/// Values `at..at + len` of a request: elements `start..start + len` of bank `bank`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) struct Segment {
    pub bank: usize,
    pub start: usize,
    pub len: usize,
    pub at: usize,
}

/// One resolved request: its value references, what they were checked against
/// (`VrEntry::need`: the type bit, and for a set the phase bit) and where its values are, in
/// request order.
#[derive(Debug, Clone)]
struct Resolved {
    vrs: Vec<ValueReference>,
    need: u8,
    segments: Vec<Segment>,
}

/// A few resolved requests of one kind (gets, or sets): a master that alternates between two
/// requests (a forward and a backward set of one unit) hits both.
#[derive(Debug, Clone, Default)]
pub(crate) struct RequestCache {
    slots: [Option<Resolved>; RequestCache::SLOTS],
    /// The slot the next new request replaces.
    next: usize,
}

impl RequestCache {
    const SLOTS: usize = 2;

    /// Where the values of `vrs` are, if this exact request (same references, same `need`)
    /// was resolved.
    #[inline(always)]
    pub(crate) fn find(&self, vrs: &[ValueReference], need: u8) -> Option<&[Segment]> {
        // The newest first: a master's initialization requests come before its step loop's.
        let hit = |k: usize| {
            self.slots[k % Self::SLOTS]
                .as_ref()
                .filter(|r| r.need == need && same_references(&r.vrs, vrs))
        };
        hit(self.next + Self::SLOTS - 1)
            .or_else(|| hit(self.next))
            .map(|r| r.segments.as_slice())
    }

    /// Remember that the values of `vrs`, checked against `need`, are at `places` (one
    /// `(bank, element)` per value, in request order; the caller has just copied them all
    /// through the full checks). Replaces the oldest request, reusing its buffers.
    #[cold]
    #[inline(never)]
    pub(crate) fn insert(
        &mut self,
        vrs: &[ValueReference],
        need: u8,
        places: impl Iterator<Item = (usize, usize)>,
    ) {
        let slot = &mut self.slots[self.next];
        self.next = (self.next + 1) % Self::SLOTS;
        let (mut kept_vrs, mut segments) = match slot.take() {
            Some(r) => (r.vrs, r.segments),
            None => (Vec::new(), Vec::new()),
        };
        kept_vrs.clear();
        kept_vrs.extend_from_slice(vrs);
        segments.clear();
        let mut n = 0;
        for (at, (bank, start)) in places.enumerate() {
            n += 1;
            match segments.last_mut() {
                Some(s) if s.bank == bank && s.start + s.len == start => s.len += 1,
                _ => segments.push(Segment {
                    bank,
                    start,
                    len: 1,
                    at,
                }),
            }
        }
        if n == vrs.len() {
            *slot = Some(Resolved {
                vrs: kept_vrs,
                need,
                segments,
            });
        }
    }
}

/// `a == b`, compared in line for the few references of a unit's inputs or outputs (a call of
/// `memcmp` costs more than the compares of up to four of them), by `memcmp` beyond.
#[inline(always)]
fn same_references(a: &[ValueReference], b: &[ValueReference]) -> bool {
    if a.len() != b.len() {
        return false;
    }
    match (a, b) {
        ([a0], [b0]) => a0 == b0,
        ([a0, a1], [b0, b1]) => (a0 == b0) & (a1 == b1),
        ([a0, a1, a2], [b0, b1, b2]) => (a0 == b0) & (a1 == b1) & (a2 == b2),
        ([a0, a1, a2, a3], [b0, b1, b2, b3]) => (a0 == b0) & (a1 == b1) & (a2 == b2) & (a3 == b3),
        _ => a == b,
    }
}

/// `dst.copy_from_slice(src)`, in line for up to four values (cheaper than a call of
/// `memcpy`), by `memcpy` beyond. Panics as `copy_from_slice` on different lengths.
#[inline(always)]
pub(crate) fn copy_values<T: Copy>(dst: &mut [T], src: &[T]) {
    match (dst, src) {
        ([d0], [s0]) => *d0 = *s0,
        ([d0, d1], [s0, s1]) => (*d0, *d1) = (*s0, *s1),
        ([d0, d1, d2], [s0, s1, s2]) => (*d0, *d1, *d2) = (*s0, *s1, *s2),
        ([d0, d1, d2, d3], [s0, s1, s2, s3]) => (*d0, *d1, *d2, *d3) = (*s0, *s1, *s2, *s3),
        (dst, src) => dst.copy_from_slice(src),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn segment(bank: usize, start: usize, len: usize, at: usize) -> Segment {
        Segment {
            bank,
            start,
            len,
            at,
        }
    }

    #[test]
    fn a_request_is_found_only_with_its_references_and_need() {
        let mut cache = RequestCache::default();
        cache.insert(&[3, 4, 5], 1, [(1, 7), (1, 8), (1, 9)].into_iter());
        assert_eq!(cache.find(&[3, 4, 5], 1), Some(&[segment(1, 7, 3, 0)][..]));
        for (vrs, need) in [
            (&[3, 4, 5][..], 2),
            (&[3, 4][..], 1),
            (&[3, 4, 5, 6][..], 1),
            (&[3, 5, 4][..], 1),
            (&[][..], 1),
        ] {
            assert!(cache.find(vrs, need).is_none(), "{vrs:?} {need}");
        }
    }

    #[test]
    fn consecutive_elements_of_one_bank_are_one_segment() {
        let mut cache = RequestCache::default();
        let places = [(0, 2), (0, 3), (1, 4), (1, 5), (1, 5), (1, 0), (0, 1)];
        cache.insert(&[9, 8, 7, 6, 6, 5, 4], 1, places.into_iter());
        assert_eq!(
            cache.find(&[9, 8, 7, 6, 6, 5, 4], 1),
            Some(
                &[
                    segment(0, 2, 2, 0),
                    segment(1, 4, 2, 2),
                    segment(1, 5, 1, 4),
                    segment(1, 0, 1, 5),
                    segment(0, 1, 1, 6),
                ][..]
            )
        );
    }

    #[test]
    fn a_request_with_a_place_missing_is_not_kept() {
        let mut cache = RequestCache::default();
        cache.insert(&[1, 2], 1, [(0, 0)].into_iter());
        assert!(cache.find(&[1, 2], 1).is_none());
    }

    #[test]
    fn in_line_compares_and_copies_are_the_slices_own() {
        for n in 0..=20usize {
            let a: Vec<u32> = (0..n as u32).map(|k| 3 * k + 1).collect();
            assert!(same_references(&a, &a.clone()), "{n}");
            for k in 0..n {
                let mut b = a.clone();
                b[k] += 1;
                assert!(!same_references(&a, &b), "{n}: differs at {k}");
            }
            assert!(!same_references(&a, &a[..n.saturating_sub(1)]) || n == 0);
            let src: Vec<f64> = a.iter().map(|&x| f64::from(x) + 0.5).collect();
            let mut dst = vec![f64::NAN; n];
            copy_values(&mut dst, &src);
            assert_eq!(dst, src, "{n}");
        }
    }

    #[test]
    fn the_oldest_of_the_slots_is_replaced() {
        let mut cache = RequestCache::default();
        cache.insert(&[1], 1, [(0, 0)].into_iter());
        cache.insert(&[2], 1, [(0, 1)].into_iter());
        assert!(cache.find(&[1], 1).is_some() && cache.find(&[2], 1).is_some());
        cache.insert(&[3], 1, [(0, 2)].into_iter());
        assert!(cache.find(&[1], 1).is_none());
        assert!(cache.find(&[2], 1).is_some() && cache.find(&[3], 1).is_some());
    }
}
