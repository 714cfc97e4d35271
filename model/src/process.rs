//! Process-wide state that the units may hold, in the two kinds an unload cannot leak.
//!
//! Some hosts load and unload a unit's library once per run (fmpy's parameter sweeps extract,
//! load, simulate and unload the unit for every run). Whatever the library allocated for the
//! whole process and still holds at `dlclose` is lost with its mapping, so a lazily built
//! cache would cost its size on every run. Process-wide state in the code the units link is
//! therefore one of these (`xtask/tests/tidy.rs` checks it):
//!
//! - [`ProcessConstant`]: a value of a `Copy` type built once — it owns no heap, so nothing
//!   outlives the mapping that holds it;
//! - [`ProcessCache`]: a value built on first use and shared by reference count, which its
//!   crate's `release_process_caches` drops; each unit calls those from its unload hook
//!   (`fmi_glue::release_at_unload!`), and the next load builds it again; [`ProcessMemo`] is
//!   the same for a few values under their keys.
//!
//! See ARCHITECTURE.md ("Process-wide state in the units") for why the caches are released at
//! unload rather than never built or kept resident.

use std::sync::{Arc, Mutex, OnceLock, PoisonError};

/// A value of a `Copy` type computed once per process (a `Copy` type has no destructor and so
/// owns no heap memory: nothing to release at unload).
pub struct ProcessConstant<T: Copy> {
    value: OnceLock<T>,
}

impl<T: Copy> ProcessConstant<T> {
    /// Empty until the first [`ProcessConstant::get_or_init`].
    pub const fn new() -> Self {
        Self {
            value: OnceLock::new(),
        }
    }

    /// The value, computed by `init` on the first call.
    pub fn get_or_init(&self, init: impl FnOnce() -> T) -> &T {
        self.value.get_or_init(init)
    }
}

impl<T: Copy> Default for ProcessConstant<T> {
    fn default() -> Self {
        Self::new()
    }
}

/// A value built on first use and shared by every user in the process until
/// [`ProcessCache::release`]; a user keeps its own reference ([`Arc`]), so a release while
/// another thread reads it (a process that exits while a unit is busy) frees nothing under
/// that reader.
pub struct ProcessCache<T> {
    slot: Mutex<Option<Arc<T>>>,
}

impl<T> ProcessCache<T> {
    /// Empty until the first [`ProcessCache::get_or_init`].
    pub const fn new() -> Self {
        Self {
            slot: Mutex::new(None),
        }
    }

    /// The cached value, built by `init` if there is none (under the cache's lock: one build
    /// however many threads ask at once).
    pub fn get_or_init(&self, init: impl FnOnce() -> T) -> Arc<T> {
        let mut slot = self.slot.lock().unwrap_or_else(PoisonError::into_inner);
        slot.get_or_insert_with(|| Arc::new(init())).clone()
    }

    /// Drops the cache's reference (the value is freed when its last user drops theirs); the
    /// next [`ProcessCache::get_or_init`] builds it again.
    pub fn release(&self) {
        let value = self
            .slot
            .lock()
            .unwrap_or_else(PoisonError::into_inner)
            .take();
        drop(value);
    }

    /// Whether a value is cached (for the tests).
    #[cfg(test)]
    fn is_built(&self) -> bool {
        self.slot
            .lock()
            .unwrap_or_else(PoisonError::into_inner)
            .is_some()
    }
}

impl<T> Default for ProcessCache<T> {
    fn default() -> Self {
        Self::new()
    }
}

/// A few values built on first use and shared by reference count, each under its key (a
/// memo of the last few distinct builds: the oldest is dropped for a new one when it is full);
/// like [`ProcessCache`], its crate's `release_process_caches` drops them all with
/// [`ProcessMemo::release`], and a user's own reference outlives both.
pub struct ProcessMemo<K, V, const N: usize> {
    slot: Mutex<Vec<(K, Arc<V>)>>,
}

impl<K: PartialEq, V, const N: usize> ProcessMemo<K, V, N> {
    /// Empty until the first [`ProcessMemo::get_or_try_init`].
    pub const fn new() -> Self {
        Self {
            slot: Mutex::new(Vec::new()),
        }
    }

    /// The value under `key`, built by `init` if there is none (under the memo's lock: one
    /// build however many threads ask at once). A failed build is not remembered.
    pub fn get_or_try_init<E>(
        &self,
        key: K,
        init: impl FnOnce() -> Result<V, E>,
    ) -> Result<Arc<V>, E> {
        let mut slot = self.slot.lock().unwrap_or_else(PoisonError::into_inner);
        if let Some((_, v)) = slot.iter().find(|(k, _)| *k == key) {
            return Ok(v.clone());
        }
        let value = Arc::new(init()?);
        if N == 0 {
            return Ok(value);
        }
        if slot.len() >= N {
            slot.remove(0);
        }
        slot.push((key, value.clone()));
        Ok(value)
    }

    /// Drops the memo's references (and the memo's own storage); the next
    /// [`ProcessMemo::get_or_try_init`] builds again.
    pub fn release(&self) {
        let values = std::mem::take(&mut *self.slot.lock().unwrap_or_else(PoisonError::into_inner));
        drop(values);
    }

    /// How many values are remembered.
    pub fn len(&self) -> usize {
        self.slot
            .lock()
            .unwrap_or_else(PoisonError::into_inner)
            .len()
    }

    /// Whether none is.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
}

impl<K: PartialEq, V, const N: usize> Default for ProcessMemo<K, V, N> {
    fn default() -> Self {
        Self::new()
    }
}

/// Releases the process caches of `model` (the vehicle preset is a [`ProcessConstant`]: there
/// are none today). A unit calls this, or the `release_process_caches` of a crate above, from
/// its unload hook.
pub fn release_process_caches() {}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_cache_builds_once_and_again_after_a_release() {
        let cache: ProcessCache<Vec<u32>> = ProcessCache::new();
        let mut builds = 0;
        let first = cache.get_or_init(|| {
            builds += 1;
            vec![1, 2, 3]
        });
        let second = cache.get_or_init(|| {
            builds += 1;
            vec![4]
        });
        assert!(Arc::ptr_eq(&first, &second));
        assert_eq!(builds, 1);
        cache.release();
        assert!(!cache.is_built());
        // A user's reference survives the release.
        assert_eq!(*first, vec![1, 2, 3]);
        let third = cache.get_or_init(|| {
            builds += 1;
            vec![5]
        });
        assert_eq!(builds, 2);
        assert_eq!(*third, vec![5]);
    }

    #[test]
    fn a_memo_builds_once_per_key_keeps_the_newest_and_forgets_failures() {
        let memo: ProcessMemo<u32, String, 2> = ProcessMemo::new();
        let mut builds = 0;
        let mut get = |k: u32| {
            memo.get_or_try_init(k, || {
                builds += 1;
                if k == 9 {
                    Err("no")
                } else {
                    Ok(format!("v{k}"))
                }
            })
        };
        let a = get(1).unwrap();
        let again = get(1).unwrap();
        assert!(Arc::ptr_eq(&a, &again));
        assert_eq!(*get(2).unwrap(), "v2");
        assert_eq!(get(9), Err("no"));
        assert_eq!(get(9), Err("no"));
        // 1 and 2 built once, the failure twice; a third key drops the oldest, 1.
        assert_eq!(*get(3).unwrap(), "v3");
        assert!(!Arc::ptr_eq(&a, &get(1).unwrap()));
        assert_eq!(builds, 6);
        assert_eq!(memo.len(), 2);
        memo.release();
        assert!(memo.is_empty());
        assert_eq!(*a, "v1");
    }

    #[test]
    fn the_last_reference_frees_the_value() {
        let cache: ProcessCache<u8> = ProcessCache::new();
        let user = cache.get_or_init(|| 7);
        assert_eq!(Arc::strong_count(&user), 2);
        cache.release();
        assert_eq!(Arc::strong_count(&user), 1);
    }
}
