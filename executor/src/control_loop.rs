//! A fixed-rate loop and its timing statistics.
//!
//! [`FixedRate`] wakes at `start + k·period`: it sleeps until a short margin before the deadline
//! (the OS wakes a sleeping thread late by tens of microseconds), then spins until the deadline.
//! A tick that comes more than a period late skips the deadlines it missed and keeps the phase.
//! [`PeriodStats`] keeps the jitter |actual period − nominal| of the last `window` ticks
//! (microseconds) and gives its percentiles (p99: nearest rank) and maximum; [`ControlLoop`]
//! combines the two.

use std::time::{Duration, Instant};

use crate::error::{Error, Result};

/// Jitter statistics over a rolling window of periods.
#[derive(Debug, Clone)]
pub struct PeriodStats {
    nominal: Duration,
    samples: Vec<f64>,
    next: usize,
    count: u64,
    max_us: f64,
    scratch: Vec<f64>,
}

impl PeriodStats {
    /// Statistics for a loop of period `nominal` over the last `window` periods (at least 1).
    pub fn new(nominal: Duration, window: usize) -> PeriodStats {
        let window = window.max(1);
        PeriodStats {
            nominal,
            samples: Vec::with_capacity(window),
            next: 0,
            count: 0,
            max_us: 0.0,
            scratch: Vec::with_capacity(window),
        }
    }

    /// Records one measured period.
    pub fn record(&mut self, period: Duration) {
        let jitter = (period.as_secs_f64() - self.nominal.as_secs_f64()).abs() * 1e6;
        let window = self.samples.capacity();
        if self.samples.len() < window {
            self.samples.push(jitter);
        } else {
            self.samples[self.next] = jitter;
        }
        self.next = (self.next + 1) % window;
        self.count += 1;
        self.max_us = self.max_us.max(jitter);
    }

    /// The nominal period (µs).
    pub fn nominal_us(&self) -> f64 {
        self.nominal.as_secs_f64() * 1e6
    }

    /// Periods recorded since the start.
    pub fn count(&self) -> u64 {
        self.count
    }

    /// Periods in the window.
    pub fn len(&self) -> usize {
        self.samples.len()
    }

    /// True before the first period.
    pub fn is_empty(&self) -> bool {
        self.samples.is_empty()
    }

    /// The `p`-th percentile (0 < p ≤ 100, nearest rank) of the jitter in the window (µs);
    /// 0 when the window is empty.
    pub fn percentile_us(&mut self, p: f64) -> f64 {
        let n = self.samples.len();
        if n == 0 {
            return 0.0;
        }
        let rank = ((p.clamp(0.0, 100.0) / 100.0) * n as f64).ceil() as usize;
        let k = rank.clamp(1, n) - 1;
        self.scratch.clear();
        self.scratch.extend_from_slice(&self.samples);
        let (_, v, _) = self.scratch.select_nth_unstable_by(k, f64::total_cmp);
        *v
    }

    /// The 99th percentile of the jitter in the window (µs).
    pub fn p99_us(&mut self) -> f64 {
        self.percentile_us(99.0)
    }

    /// The largest jitter in the window (µs).
    pub fn window_max_us(&self) -> f64 {
        self.samples.iter().copied().fold(0.0, f64::max)
    }

    /// The largest jitter since the start (µs).
    pub fn max_us(&self) -> f64 {
        self.max_us
    }
}

/// One wake-up of a [`FixedRate`] loop.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Tick {
    /// When it woke.
    pub at: Instant,
    /// Time since the previous tick (`None` for the first).
    pub since_last: Option<Duration>,
    /// Deadlines skipped because the loop was more than a period late.
    pub missed: u64,
    /// Ticks before this one.
    pub index: u64,
}

/// Wakes at a fixed rate: sleep to just before each deadline, then spin.
#[derive(Debug, Clone)]
pub struct FixedRate {
    period: Duration,
    spin: Duration,
    next: Option<Instant>,
    last: Option<Instant>,
    index: u64,
    missed: u64,
}

impl FixedRate {
    /// A loop of period `period` (not zero) that spins for the last `spin` before each
    /// deadline.
    pub fn new(period: Duration, spin: Duration) -> Result<FixedRate> {
        if period.is_zero() {
            return Err(Error::InvalidInput(
                "the loop period must not be zero".into(),
            ));
        }
        Ok(FixedRate {
            period,
            spin,
            next: None,
            last: None,
            index: 0,
            missed: 0,
        })
    }

    /// A loop at `rate_hz` (finite, positive, at most 100 kHz).
    pub fn from_rate(rate_hz: f64, spin: Duration) -> Result<FixedRate> {
        FixedRate::new(period_of(rate_hz)?, spin)
    }

    /// The nominal period.
    pub fn period(&self) -> Duration {
        self.period
    }

    /// Deadlines skipped since the start.
    pub fn missed(&self) -> u64 {
        self.missed
    }

    /// The next deadline (`None` before the first tick).
    pub fn next_deadline(&self) -> Option<Instant> {
        self.next
    }

    /// Waits for the next deadline (the first tick is at once).
    pub fn wait(&mut self) -> Tick {
        let deadline = *self.next.get_or_insert_with(Instant::now);
        let now = Instant::now();
        if let Some(sleep) = deadline.checked_duration_since(now + self.spin) {
            std::thread::sleep(sleep);
        }
        while Instant::now() < deadline {
            std::hint::spin_loop();
        }
        let at = Instant::now();
        // Skip whole periods missed, keeping the phase.
        let late = at.saturating_duration_since(deadline);
        let missed = (late.as_nanos() / self.period.as_nanos()) as u64;
        self.missed += missed;
        self.next = Some(deadline + self.period * (missed as u32 + 1));
        let tick = Tick {
            at,
            since_last: self.last.map(|l| at - l),
            missed,
            index: self.index,
        };
        self.last = Some(at);
        self.index += 1;
        tick
    }
}

/// The period of a rate in Hz (finite, positive, at most 100 kHz).
pub fn period_of(rate_hz: f64) -> Result<Duration> {
    if !rate_hz.is_finite() || rate_hz <= 0.0 || rate_hz > 100_000.0 {
        return Err(Error::InvalidInput(format!(
            "a rate must be in (0, 100000] Hz, got {rate_hz}"
        )));
    }
    Ok(Duration::from_secs_f64(1.0 / rate_hz))
}

/// A fixed-rate loop that records its periods.
#[derive(Debug, Clone)]
pub struct ControlLoop {
    rate: FixedRate,
    stats: PeriodStats,
}

impl ControlLoop {
    /// A loop at `rate_hz` spinning `spin` before each deadline, with statistics over the last
    /// `window` periods.
    pub fn new(rate_hz: f64, spin: Duration, window: usize) -> Result<ControlLoop> {
        let rate = FixedRate::from_rate(rate_hz, spin)?;
        let stats = PeriodStats::new(rate.period(), window);
        Ok(ControlLoop { rate, stats })
    }

    /// The nominal period.
    pub fn period(&self) -> Duration {
        self.rate.period()
    }

    /// Waits for the next tick and records its period.
    pub fn wait(&mut self) -> Tick {
        let tick = self.rate.wait();
        if let Some(p) = tick.since_last {
            self.stats.record(p);
        }
        tick
    }

    /// The timing statistics.
    pub fn stats(&mut self) -> &mut PeriodStats {
        &mut self.stats
    }

    /// Deadlines skipped since the start.
    pub fn missed(&self) -> u64 {
        self.rate.missed()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const NOMINAL: Duration = Duration::from_millis(2);

    fn us(n: u64) -> Duration {
        Duration::from_micros(n)
    }

    #[test]
    fn p99_and_max_of_synthetic_periods() {
        let mut s = PeriodStats::new(NOMINAL, 1000);
        assert_eq!(s.p99_us(), 0.0);
        // Jitter 0, 1, …, 99 µs, half early and half late.
        for k in 0..100u64 {
            s.record(if k % 2 == 0 {
                us(2000 + k)
            } else {
                us(2000 - k)
            });
        }
        assert_eq!(s.len(), 100);
        assert!((s.p99_us() - 98.0).abs() < 1e-6, "{}", s.p99_us());
        assert!((s.percentile_us(50.0) - 49.0).abs() < 1e-6);
        assert!((s.max_us() - 99.0).abs() < 1e-6);
        assert!((s.nominal_us() - 2000.0).abs() < 1e-9);
        // One outlier in a thousand does not move the p99; twenty do.
        let mut s = PeriodStats::new(NOMINAL, 1000);
        for _ in 0..999 {
            s.record(us(2010));
        }
        s.record(us(7000));
        assert!((s.p99_us() - 10.0).abs() < 1e-6);
        assert!((s.max_us() - 5000.0).abs() < 1e-6);
        for _ in 0..20 {
            s.record(us(2500));
        }
        assert!((s.p99_us() - 500.0).abs() < 1e-6);
    }

    #[test]
    fn the_window_rolls() {
        let mut s = PeriodStats::new(NOMINAL, 10);
        for _ in 0..100 {
            s.record(us(3000));
        }
        for _ in 0..10 {
            s.record(us(2001));
        }
        assert_eq!(s.len(), 10);
        assert_eq!(s.count(), 110);
        assert!((s.p99_us() - 1.0).abs() < 1e-6);
        assert!((s.window_max_us() - 1.0).abs() < 1e-6);
        assert!((s.max_us() - 1000.0).abs() < 1e-6);
    }

    #[test]
    fn rates_must_make_sense() {
        assert!(period_of(0.0).is_err());
        assert!(period_of(-5.0).is_err());
        assert!(period_of(f64::NAN).is_err());
        assert_eq!(period_of(500.0).unwrap(), Duration::from_millis(2));
        assert!(FixedRate::new(Duration::ZERO, Duration::ZERO).is_err());
    }

    #[test]
    fn ticks_keep_the_rate_and_skip_missed_deadlines() {
        let mut r = FixedRate::new(Duration::from_millis(2), Duration::from_micros(200)).unwrap();
        let first = r.wait();
        assert_eq!((first.index, first.since_last), (0, None));
        let d0 = r.next_deadline().unwrap();
        for _ in 0..20 {
            r.wait();
        }
        // The 20th tick comes no earlier than its deadline, 19 periods after d0 (the loop never
        // runs ahead of its deadlines). Measured from the deadline, not from when the first
        // tick happened to run, which a stalled CPU can make late.
        assert!(Instant::now() >= d0 + Duration::from_millis(2) * 19);
        // Late by five periods: those deadlines are skipped, the phase is kept.
        std::thread::sleep(Duration::from_millis(10));
        let late = r.wait();
        assert!(late.missed >= 4, "{late:?}");
        r.wait();
        let d1 = r.next_deadline().unwrap();
        assert_eq!(d1.duration_since(d0).as_nanos() % 2_000_000, 0);
        assert!(d1 > d0);
    }

    #[test]
    fn the_control_loop_records_its_periods() {
        let mut c = ControlLoop::new(1000.0, Duration::from_micros(200), 100).unwrap();
        for _ in 0..11 {
            c.wait();
        }
        assert_eq!(c.stats().count(), 10);
        assert_eq!(c.period(), Duration::from_millis(1));
    }
}
