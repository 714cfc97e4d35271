//! Resident memory of the study process, sampled as runs finish: what a long study's summary
//! reports as growth (a leak per run shows as growth proportional to the runs flown).

use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Mutex;

/// The process's resident set size in bytes (`VmRSS` of `/proc/self/status`, Linux); `None`
/// elsewhere.
fn resident_bytes() -> Option<u64> {
    let text = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = text.lines().find(|l| l.starts_with("VmRSS:"))?;
    let kib: u64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kib * 1024)
}

/// Samples of the resident size: at the `baseline`-th finished run, then every `every` runs,
/// and at [`MemorySampler::finish`].
pub struct MemorySampler {
    finished: AtomicUsize,
    baseline: usize,
    every: usize,
    samples: Mutex<Vec<(usize, u64)>>,
}

/// The figures a summary gives.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MemoryReport {
    /// The finished-run count of the baseline sample, and its resident bytes.
    pub baseline_run: usize,
    pub baseline_bytes: u64,
    /// The last sample's run count and bytes.
    pub last_run: usize,
    pub last_bytes: u64,
    /// The largest sample after the baseline.
    pub max_bytes: u64,
    pub samples: usize,
}

impl MemoryReport {
    /// Bytes gained from the baseline to the last sample (negative: shrank).
    pub fn growth(&self) -> i64 {
        self.last_bytes as i64 - self.baseline_bytes as i64
    }

    /// One sentence for the summary.
    pub fn sentence(&self) -> String {
        let mib = |b: u64| b as f64 / (1024.0 * 1024.0);
        format!(
            "Resident memory: {:.1} MiB at run {}, {:.1} MiB at run {} (growth {:+.3} MiB; \
             largest {:.1} MiB; {} samples).",
            mib(self.baseline_bytes),
            self.baseline_run,
            mib(self.last_bytes),
            self.last_run,
            self.growth() as f64 / (1024.0 * 1024.0),
            mib(self.max_bytes),
            self.samples
        )
    }
}

impl MemorySampler {
    /// For a study of `runs` runs: the baseline at run 1,000 (or half way for smaller
    /// studies, once the first runs have grown the allocator's pools), then 100 samples.
    pub fn for_runs(runs: usize) -> Self {
        let baseline = 1000.min(runs / 2).max(1);
        Self {
            finished: AtomicUsize::new(0),
            baseline,
            every: (runs / 100).max(1),
            samples: Mutex::new(Vec::new()),
        }
    }

    /// Called once per finished run (from any thread).
    pub fn run_finished(&self) {
        let n = self.finished.fetch_add(1, Ordering::Relaxed) + 1;
        if n == self.baseline
            || (n > self.baseline && (n - self.baseline).is_multiple_of(self.every))
        {
            self.sample(n);
        }
    }

    fn sample(&self, n: usize) {
        if let Some(bytes) = resident_bytes() {
            let mut s = self.samples.lock().unwrap_or_else(|e| e.into_inner());
            s.push((n, bytes));
        }
    }

    /// The last sample, and the report (`None` before the baseline was reached or without
    /// `/proc`).
    pub fn finish(&self) -> Option<MemoryReport> {
        let n = self.finished.load(Ordering::Relaxed);
        if n >= self.baseline {
            self.sample(n);
        }
        let s = self.samples.lock().unwrap_or_else(|e| e.into_inner());
        let &(baseline_run, baseline_bytes) = s.first()?;
        let &(last_run, last_bytes) = s.last()?;
        Some(MemoryReport {
            baseline_run,
            baseline_bytes,
            last_run,
            last_bytes,
            max_bytes: s.iter().map(|&(_, b)| b).max().unwrap_or(last_bytes),
            samples: s.len(),
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn samples_start_at_the_baseline_and_end_at_the_last_run() {
        let m = MemorySampler::for_runs(10);
        for _ in 0..10 {
            m.run_finished();
        }
        let r = m.finish().unwrap();
        assert_eq!(r.baseline_run, 5);
        assert_eq!(r.last_run, 10);
        assert!(r.baseline_bytes > 0 && r.max_bytes >= r.last_bytes);
        assert!(r.samples >= 2);
        // Nothing before the baseline.
        assert!(MemorySampler::for_runs(10).finish().is_none());
    }
}
