//! Progress reporting with cancellation, per-stage wall-clock timings and the process's peak
//! memory: what every long operation (reconstruction, scan, export) reports through.

use std::time::Instant;

/// Receives `(fraction done in 0..=1, stage name)` before each stage; returning `false` cancels.
pub trait Progress {
    /// Reports progress; returns `false` to cancel.
    fn report(&mut self, fraction: f64, stage: &str) -> bool;
}

impl<F: FnMut(f64, &str) -> bool> Progress for F {
    fn report(&mut self, fraction: f64, stage: &str) -> bool {
        self(fraction, stage)
    }
}

/// A part of a longer operation: the fractions `0..=1` it reports become `start..=end` of the
/// whole, passed on to the whole's [`Progress`] with the stage names unchanged.
pub struct Part<'a> {
    whole: &'a mut dyn Progress,
    start: f64,
    end: f64,
}

impl<'a> Part<'a> {
    /// The part from `start` to `end` (fractions of the whole, `start <= end`) of `whole`.
    pub fn new(whole: &'a mut dyn Progress, start: f64, end: f64) -> Part<'a> {
        Part { whole, start, end }
    }
}

impl Progress for Part<'_> {
    fn report(&mut self, fraction: f64, stage: &str) -> bool {
        self.whole
            .report(self.start + fraction * (self.end - self.start), stage)
    }
}

/// Ignores progress and never cancels.
pub struct NoProgress;

impl Progress for NoProgress {
    fn report(&mut self, _: f64, _: &str) -> bool {
        true
    }
}

/// Wall-clock time per stage, in milliseconds, in the order run.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Timings {
    /// `(stage, milliseconds)` in the order run.
    pub stages: Vec<(&'static str, f64)>,
}

impl Timings {
    /// Runs `f`, recording its time under `stage`.
    pub fn time<T>(&mut self, stage: &'static str, f: impl FnOnce() -> T) -> T {
        let start = Instant::now();
        let result = f();
        self.stages
            .push((stage, start.elapsed().as_secs_f64() * 1e3));
        result
    }

    /// Milliseconds of `stage` (0 if it did not run).
    pub fn get(&self, stage: &str) -> f64 {
        self.stages
            .iter()
            .filter(|(s, _)| *s == stage)
            .map(|(_, t)| t)
            .sum()
    }

    /// Milliseconds of all stages.
    pub fn total(&self) -> f64 {
        self.stages.iter().map(|(_, t)| t).sum()
    }
}

/// CPU time the process has used so far, all threads, user + system, ms (`getrusage`);
/// `None` where unavailable. Benchmarks quote it beside wall time on shared machines.
pub fn process_cpu_ms() -> Option<f64> {
    #[cfg(target_os = "linux")]
    {
        let mut usage = std::mem::MaybeUninit::<libc::rusage>::zeroed();
        // SAFETY: getrusage writes a whole `rusage` into the pointer it is given.
        let usage = unsafe {
            if libc::getrusage(libc::RUSAGE_SELF, usage.as_mut_ptr()) != 0 {
                return None;
            }
            usage.assume_init()
        };
        let ms = |t: libc::timeval| t.tv_sec as f64 * 1e3 + t.tv_usec as f64 * 1e-3;
        Some(ms(usage.ru_utime) + ms(usage.ru_stime))
    }
    #[cfg(not(target_os = "linux"))]
    {
        None
    }
}

/// The process's peak resident set (Linux `VmHWM`), MiB; `None` where unavailable.
pub fn peak_resident_memory_mib() -> Option<f64> {
    let status = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = status.lines().find(|l| l.starts_with("VmHWM:"))?;
    let kib: f64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kib / 1024.0)
}
