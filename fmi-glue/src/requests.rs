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

/// Where the values of one resolved request are.
#[derive(Debug, Clone, PartialEq, Eq)]
enum Places {
    /// Elements `start..start + n` of bank `bank`, in order (a unit's outputs or inputs read
    /// or set as one block).
    Run { bank: usize, start: usize },
    /// One `(bank, element)` per value.
    Each(Vec<(usize, usize)>),
}

/// One resolved request: its value references, what they were checked against
/// (`VrEntry::need`: the type bit, and for a set the phase bit) and where each value is.
#[derive(Debug, Clone)]
struct Resolved {
    vrs: Vec<ValueReference>,
    need: u8,
    places: Places,
}

/// A few resolved requests of one kind (gets, or sets): a master that alternates between two
/// requests (a forward and a backward set of one unit) hits both.
#[derive(Debug, Clone, Default)]
pub(crate) struct RequestCache {
    slots: [Option<Resolved>; RequestCache::SLOTS],
    /// The slot the next new request replaces.
    next: usize,
}

/// What a hit resolved to: the bank elements of the request's values, in request order.
#[derive(Debug, Clone, Copy)]
pub(crate) enum Hit<'a> {
    /// Elements `start..start + n` of bank `bank`.
    Run { bank: usize, start: usize },
    /// `(bank, element)` of each value.
    Each(&'a [(usize, usize)]),
}

impl RequestCache {
    const SLOTS: usize = 2;

    /// The places of `vrs` if this exact request (same references, same `need`) was resolved.
    #[inline(always)]
    pub(crate) fn find(&self, vrs: &[ValueReference], need: u8) -> Option<Hit<'_>> {
        self.slots.iter().flatten().find_map(|r| {
            (r.need == need && r.vrs.as_slice() == vrs).then(|| match &r.places {
                Places::Run { bank, start } => Hit::Run {
                    bank: *bank,
                    start: *start,
                },
                Places::Each(places) => Hit::Each(places),
            })
        })
    }

    /// Remember that every value of `vrs`, checked against `need`, is at `places` (in request
    /// order; the caller has just copied them all through the full checks). Replaces the
    /// oldest request, reusing its buffers.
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
        let old = slot.take();
        let (mut keep_vrs, mut each) = match old {
            Some(Resolved {
                vrs,
                places: Places::Each(each),
                ..
            }) => (vrs, each),
            Some(Resolved { vrs, .. }) => (vrs, Vec::new()),
            None => (Vec::new(), Vec::new()),
        };
        keep_vrs.clear();
        keep_vrs.extend_from_slice(vrs);
        each.clear();
        each.extend(places);
        if each.len() != vrs.len() {
            return;
        }
        let run = each.first().copied().filter(|&(bank, start)| {
            each.iter()
                .enumerate()
                .all(|(k, &p)| p == (bank, start + k))
        });
        let places = match run {
            Some((bank, start)) => Places::Run { bank, start },
            None => Places::Each(each),
        };
        *slot = Some(Resolved {
            vrs: keep_vrs,
            need,
            places,
        });
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_request_is_found_only_with_its_references_and_need() {
        let mut cache = RequestCache::default();
        cache.insert(&[3, 4, 5], 1, [(1, 7), (1, 8), (1, 9)].into_iter());
        assert!(matches!(
            cache.find(&[3, 4, 5], 1),
            Some(Hit::Run { bank: 1, start: 7 })
        ));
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
    fn places_that_are_not_one_run_are_kept_one_by_one() {
        let mut cache = RequestCache::default();
        let places = [(0, 2), (0, 1), (1, 3)];
        cache.insert(&[9, 8, 7], 1, places.into_iter());
        let found = cache.find(&[9, 8, 7], 1);
        assert!(
            matches!(found, Some(Hit::Each(p)) if p == places),
            "{found:?}"
        );
        cache.insert(&[1, 2], 1, [(0, 4), (1, 5)].into_iter());
        assert!(matches!(cache.find(&[1, 2], 1), Some(Hit::Each(_))));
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
