//! The built-in simulator as a live source, the daemon's default, so that `navd` runs on any
//! machine: [`SimImuSource`] (ingest thread) runs [`Simulator`] on a scenario and releases
//! each IMU sample when it is due on the wall clock; the GNSS fixes it produces go through a
//! bounded channel to [`SimGnssSource`] (aiding thread).
//!
//! **Clock domain.** `CLOCK_MONOTONIC` seconds, anchored when the first sample is asked for:
//! with `start` that instant and `t0` the scenario's first epoch, every simulated time maps to
//! `t = start + (t_sim - t0)`, IMU samples (minus the configured `latency_s`) and GNSS fixes
//! (measurement and arrival) alike, so the fixes keep their measurement/arrival spacing.
//! Sample `k` is released at `start + (t_k - t0) / speed`: at `speed = 1` the sample times
//! follow the monotonic clock; at another speed they run `speed` times as fast as it, so a
//! faster or slower simulation can only be combined with its own GNSS (not with a live
//! source). `speed = 0` releases samples as fast as the consumer takes them
//! ([`ImuSource::can_wait`] is then true). The simulated clock never jumps.
//!
//! **End of the scenario.** Unless `at_end = "end"`, the simulated vehicle does not vanish:
//! the scenario is extended by a deceleration to rest (if it ends moving) and a static
//! segment of `rest_duration_s` (default 1e8 s, three years), with the scenario's IMU and GNSS.
//! With `at_end = "end"`, the fixes measured before the end but due after it are delivered and
//! the source ends.
//!
//! **Samples.** Increments by default (`output = "increments"`, each covering
//! `(t_{k-1}, t_k]`, the first at `t0 + dt`, exactly [`crate::sim::SimEpoch::increment`]), or
//! instantaneous rates (`output = "rates"`, from `t0`). The GNSS fix of an epoch is sent when
//! that epoch's sample is released, i.e. when the simulation reaches its arrival time; a full
//! channel drops it and counts. Nothing is allocated per sample.

use std::path::PathBuf;
use std::sync::Arc;
use std::sync::atomic::{AtomicU64, Ordering};
use std::time::Duration;

use crossbeam_channel::{Receiver, Sender, TryRecvError, TrySendError, bounded};
use serde::Deserialize;

use super::pace::{DEFAULT_SPIN_WINDOW_US, Pacer};
use super::{AidSource, GpsTime, ImuInput, ImuPoll, ImuSource, MAX_QUEUE_CAPACITY, SourceError};
use crate::daemon::clock::{monotonic_ns, ns_to_s, s_to_ns};
use crate::gnss::GnssFix;
use crate::imu::{ImuSample, SampleKind};
use crate::measurements::Aid;
use crate::sim::{Scenario, SegmentCommand, Simulator};

/// The scenario used when none is configured (`config/sim/drive15.toml`, built in so that the
/// daemon needs no file): a 15-minute drive from rest with a mid-grade MEMS IMU at 200 Hz and
/// 1 Hz GNSS.
pub const BUILTIN_SCENARIO: &str = include_str!("../../../config/sim/drive15.toml");

/// Default rest after the scenario (s): about three years.
pub const DEFAULT_REST_DURATION_S: f64 = 1e8;

/// Default capacity of the channel of simulated fixes (fixes).
pub const DEFAULT_GNSS_QUEUE: usize = 64;

/// What the simulated IMU outputs.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum SimOutput {
    /// Angle and velocity increments over `(t_{k-1}, t_k]`.
    #[default]
    Increments,
    /// Angular rate and specific force at `t_k`.
    Rates,
}

impl SimOutput {
    /// The sample kind.
    pub fn kind(self) -> SampleKind {
        match self {
            Self::Increments => SampleKind::Increments,
            Self::Rates => SampleKind::Rates,
        }
    }
}

/// What happens when the scenario is over.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum AtEnd {
    /// Stop (if moving, after a deceleration) and stay at rest for `rest_duration_s`.
    #[default]
    Rest,
    /// End the source.
    End,
}

/// `[imu]` with `source = "sim"`. Every key is optional.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SimImuConfig {
    /// Scenario file (navd-sim format); default: [`BUILTIN_SCENARIO`].
    pub scenario: Option<PathBuf>,
    /// Wall-clock speed factor (1 = real time; 0 = as fast as possible). Default 1.
    pub speed: f64,
    /// `"increments"` (default) or `"rates"`.
    pub output: SimOutput,
    /// `"rest"` (default) or `"end"`.
    pub at_end: AtEnd,
    /// Length of the rest after the scenario (s). Default [`DEFAULT_REST_DURATION_S`].
    pub rest_duration_s: f64,
    /// Last part of each wait spent spinning (us); 0 = sleep only. Default 50.
    pub spin_window_us: u64,
    /// Fixed IMU latency subtracted from the sample times (s). Default 0.
    pub latency_s: f64,
}

impl Default for SimImuConfig {
    fn default() -> Self {
        Self {
            scenario: None,
            speed: 1.0,
            output: SimOutput::Increments,
            at_end: AtEnd::Rest,
            rest_duration_s: DEFAULT_REST_DURATION_S,
            spin_window_us: DEFAULT_SPIN_WINDOW_US,
            latency_s: 0.0,
        }
    }
}

/// `[gnss]` with `source = "sim"`: the fixes of the `[imu]` simulator (which must then be
/// `source = "sim"` too). Every key is optional.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SimGnssConfig {
    /// Capacity of the channel from the simulator (fixes), at most [`MAX_QUEUE_CAPACITY`].
    /// Default 64.
    pub queue_capacity: usize,
}

impl Default for SimGnssConfig {
    fn default() -> Self {
        Self {
            queue_capacity: DEFAULT_GNSS_QUEUE,
        }
    }
}

impl SimGnssConfig {
    /// Checks every value (the error names the bad key): `queue_capacity` at most
    /// [`MAX_QUEUE_CAPACITY`] (a larger one would be clamped by [`SimGnssConfig::channel`]).
    pub fn check(&self) -> Result<(), String> {
        if self.queue_capacity > MAX_QUEUE_CAPACITY {
            return Err(format!(
                "queue_capacity {} exceeds {MAX_QUEUE_CAPACITY}",
                self.queue_capacity
            ));
        }
        Ok(())
    }

    /// The channel connecting the two halves: the sender goes to the ingest thread (into
    /// [`SimImuConfig::build`]), the receiver to the aiding thread ([`SimGnssConfig::build`]).
    pub fn channel(&self) -> (SimGnssSender, SimGnssReceiver) {
        sim_gnss_channel(self.queue_capacity)
    }

    /// The aiding source over `rx` (call in the aiding thread).
    pub fn build(&self, rx: SimGnssReceiver) -> Result<Box<dyn AidSource>, SourceError> {
        Ok(Box::new(SimGnssSource::new(rx)))
    }
}

/// Sending half of the simulated-fix channel (`Send`; owned by [`SimImuSource`]).
#[derive(Debug, Clone)]
pub struct SimGnssSender {
    tx: Sender<Aid>,
    dropped: Arc<AtomicU64>,
}

/// Receiving half of the simulated-fix channel (`Send`; owned by [`SimGnssSource`]).
#[derive(Debug)]
pub struct SimGnssReceiver {
    rx: Receiver<Aid>,
    dropped: Arc<AtomicU64>,
}

/// A bounded channel of `capacity` simulated fixes, at least 1 and at most
/// [`MAX_QUEUE_CAPACITY`] (the channel allocates its slots up front).
pub fn sim_gnss_channel(capacity: usize) -> (SimGnssSender, SimGnssReceiver) {
    let (tx, rx) = bounded(capacity.clamp(1, MAX_QUEUE_CAPACITY));
    let dropped = Arc::new(AtomicU64::new(0));
    (
        SimGnssSender {
            tx,
            dropped: Arc::clone(&dropped),
        },
        SimGnssReceiver { rx, dropped },
    )
}

impl SimGnssSender {
    /// Sends without waiting; a full channel drops the fix and counts it (a receiver that is
    /// gone drops silently).
    fn send(&self, aid: Aid) -> bool {
        match self.tx.try_send(aid) {
            Ok(()) => true,
            Err(TrySendError::Full(_)) => {
                self.dropped.fetch_add(1, Ordering::Relaxed);
                false
            }
            Err(TrySendError::Disconnected(_)) => false,
        }
    }
}

/// Counters of [`SimImuSource`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct SimStats {
    /// IMU samples released.
    pub samples: u64,
    /// GNSS fixes sent to the aiding thread.
    pub fixes_sent: u64,
    /// GNSS fixes dropped because the channel was full.
    pub fixes_dropped: u64,
}

/// A sample computed but not yet released, with its due time.
#[derive(Debug, Clone, Copy)]
struct Pending {
    input: ImuInput,
    due_ns: i64,
}

/// The simulated IMU; see the module documentation.
#[derive(Debug)]
pub struct SimImuSource {
    sim: Simulator,
    name: String,
    output: SimOutput,
    speed: f64,
    latency_s: f64,
    rate_hz: f64,
    t0: f64,
    pacer: Pacer,
    /// `CLOCK_MONOTONIC` (ns) of the first request, once made.
    start_ns: Option<i64>,
    pending: Option<Pending>,
    /// A fix the simulator delivered at an epoch that gave no sample (increments at `t0`).
    fix_waiting: Option<GnssFix>,
    gnss: Option<SimGnssSender>,
    /// The channel's drop counter (kept after the sender is dropped at the end).
    dropped: Option<Arc<AtomicU64>>,
    /// Sequence number of the next epoch.
    k: u64,
    ended: bool,
    stats: SimStats,
}

fn io_err(source_name: &str, message: impl Into<String>) -> SourceError {
    SourceError::Io {
        source_name: source_name.to_owned(),
        message: message.into(),
    }
}

/// Appends a deceleration to rest (if the scenario ends moving) and a static segment of
/// `rest_s` seconds.
fn extend_with_rest(scenario: &mut Scenario, rest_s: f64) {
    // The speed at the end as the profile tracks it: the last accelerate target, else the
    // initial speed (segment targets are reached exactly).
    let speed = scenario
        .segments
        .iter()
        .rev()
        .find_map(|s| match *s {
            SegmentCommand::Accelerate { speed, .. } => Some(speed),
            _ => None,
        })
        .unwrap_or(scenario.start.speed);
    if speed != 0.0 {
        // A 2 s ramp and a plateau of at most 1 m/s^2.
        let ramp = 2.0;
        scenario.segments.push(SegmentCommand::Accelerate {
            duration: (speed.abs() + ramp).max(10.0),
            ramp,
            speed: 0.0,
        });
    }
    scenario
        .segments
        .push(SegmentCommand::Static { duration: rest_s });
}

impl SimImuConfig {
    /// The scenario as configured, extended with the rest unless `at_end = "end"`, and its
    /// description.
    pub fn scenario(&self) -> Result<(Scenario, String), SourceError> {
        let (mut scenario, name) = match &self.scenario {
            Some(path) => {
                let name = format!("sim {}", path.display());
                let s = Scenario::from_file(path).map_err(|e| io_err(&name, e.to_string()))?;
                (s, name)
            }
            None => {
                let name = "sim (built-in drive15)".to_owned();
                let s = Scenario::from_toml(BUILTIN_SCENARIO, "built-in drive15", "drive15")
                    .map_err(|e| io_err(&name, e.to_string()))?;
                (s, name)
            }
        };
        if !(self.speed.is_finite() && self.speed >= 0.0) {
            return Err(io_err(&name, format!("speed {} must be >= 0", self.speed)));
        }
        if !self.latency_s.is_finite() {
            return Err(io_err(&name, "latency_s must be finite"));
        }
        if self.at_end == AtEnd::Rest {
            if !(self.rest_duration_s.is_finite() && self.rest_duration_s > 0.0) {
                return Err(io_err(&name, "rest_duration_s must be > 0"));
            }
            extend_with_rest(&mut scenario, self.rest_duration_s);
        }
        Ok((scenario, name))
    }

    /// The source (call in the ingest thread); `gnss` receives the simulated fixes (`None`:
    /// they are discarded).
    pub fn build(&self, gnss: Option<SimGnssSender>) -> Result<Box<dyn ImuSource>, SourceError> {
        Ok(Box::new(SimImuSource::new(self, gnss)?))
    }
}

impl SimImuSource {
    /// The source for `cfg`; see [`SimImuConfig::build`].
    pub fn new(cfg: &SimImuConfig, gnss: Option<SimGnssSender>) -> Result<Self, SourceError> {
        let (scenario, name) = cfg.scenario()?;
        let sim = Simulator::new(&scenario).map_err(|e| io_err(&name, e.to_string()))?;
        Ok(Self {
            t0: sim.t0(),
            rate_hz: scenario.imu.rate_hz,
            sim,
            name,
            output: cfg.output,
            speed: cfg.speed,
            latency_s: cfg.latency_s,
            pacer: Pacer::new(Duration::from_micros(cfg.spin_window_us)),
            start_ns: None,
            pending: None,
            fix_waiting: None,
            dropped: gnss.as_ref().map(|g| Arc::clone(&g.dropped)),
            gnss,
            k: 0,
            ended: false,
            stats: SimStats::default(),
        })
    }

    /// What the samples hold.
    pub fn kind(&self) -> SampleKind {
        self.output.kind()
    }

    /// `CLOCK_MONOTONIC` (s) that the scenario's first epoch maps to, once the first sample
    /// was asked for.
    pub fn start_mono_s(&self) -> Option<f64> {
        self.start_ns.map(ns_to_s)
    }

    /// The simulator's first epoch time (s, simulation clock).
    pub fn t0(&self) -> f64 {
        self.t0
    }

    /// Counters.
    pub fn stats(&self) -> SimStats {
        SimStats {
            fixes_dropped: self
                .dropped
                .as_ref()
                .map_or(0, |d| d.load(Ordering::Relaxed)),
            ..self.stats
        }
    }

    /// A simulated time in the daemon's clock domain.
    #[inline]
    fn map_time(&self, start_s: f64, t_sim: f64) -> f64 {
        start_s + (t_sim - self.t0)
    }

    fn send_fix(&mut self, start_s: f64, f: &GnssFix) {
        let Some(g) = &self.gnss else {
            return;
        };
        let fix = GnssFix {
            t: self.map_time(start_s, f.t),
            t_arrival: self.map_time(start_s, f.t_arrival),
            ..*f
        };
        if g.send(Aid::Gnss(fix)) {
            self.stats.fixes_sent += 1;
        }
    }

    /// The next sample from the simulator (with any fix delivered at its epoch sent when it
    /// is released), or `None` at the end of the run.
    fn compute_next(&mut self, start_ns: i64) -> Option<Pending> {
        let start_s = ns_to_s(start_ns);
        loop {
            let e = self.sim.next_epoch()?;
            let k = self.k;
            self.k += 1;
            let sample: Option<ImuSample> = match self.output {
                SimOutput::Increments => e.increment,
                SimOutput::Rates => Some(e.rates),
            };
            if let Some(f) = e.gnss {
                // At most one fix per epoch; one held over from a sample-less epoch goes first.
                if let Some(w) = self.fix_waiting.replace(f) {
                    self.send_fix(start_s, &w);
                }
            }
            let Some(s) = sample else {
                continue;
            };
            let due_ns = if self.speed > 0.0 {
                start_ns.saturating_add(s_to_ns((s.t - self.t0) / self.speed))
            } else {
                start_ns
            };
            let sample = ImuSample {
                t: self.map_time(start_s, s.t) - self.latency_s,
                ..s
            };
            return Some(Pending {
                input: ImuInput {
                    sample,
                    seq: Some(k),
                    t_send_ns: 0,
                    gps: GpsTime::UNKNOWN,
                },
                due_ns,
            });
        }
    }
}

impl ImuSource for SimImuSource {
    fn next(&mut self, timeout: Duration) -> Result<ImuPoll, SourceError> {
        if self.ended {
            return Ok(ImuPoll::End);
        }
        let start_ns = *self.start_ns.get_or_insert_with(monotonic_ns);
        let p = match self.pending.take() {
            Some(p) => p,
            None => match self.compute_next(start_ns) {
                Some(p) => p,
                None => {
                    // The run is over: deliver what a receiver would still have sent.
                    let start_s = ns_to_s(start_ns);
                    if let Some(w) = self.fix_waiting.take() {
                        self.send_fix(start_s, &w);
                    }
                    for f in self.sim.drain_pending_gnss() {
                        self.send_fix(start_s, &f);
                    }
                    self.ended = true;
                    self.gnss = None;
                    return Ok(ImuPoll::End);
                }
            },
        };
        if !self.pacer.wait_due(p.due_ns, timeout) {
            self.pending = Some(p);
            return Ok(ImuPoll::Timeout);
        }
        if let Some(w) = self.fix_waiting.take() {
            self.send_fix(ns_to_s(start_ns), &w);
        }
        let mut input = p.input;
        input.t_send_ns = monotonic_ns();
        self.stats.samples += 1;
        Ok(ImuPoll::Sample(input))
    }

    fn describe(&self) -> String {
        self.name.clone()
    }

    /// The wall-clock rate: the scenario's IMU rate times the speed (the IMU rate itself when
    /// running as fast as possible).
    fn nominal_rate_hz(&self) -> f64 {
        if self.speed > 0.0 {
            self.rate_hz * self.speed
        } else {
            self.rate_hz
        }
    }

    fn can_wait(&self) -> bool {
        self.speed == 0.0
    }
}

/// The simulator's GNSS fixes in the aiding thread.
///
/// `poll(t)` hands out the fixes received whose arrival time is at or before `t` (a fix that
/// arrived on the channel ahead of the aiding thread's epoch waits for it, so that a fix is
/// fused before the first epoch at or after its arrival, as in `navd-replay`). It never waits.
#[derive(Debug)]
pub struct SimGnssSource {
    rx: SimGnssReceiver,
    /// A fix received but not yet due.
    held: Option<Aid>,
    disconnected: bool,
    delivered: u64,
}

impl SimGnssSource {
    /// The source over `rx`.
    pub fn new(rx: SimGnssReceiver) -> Self {
        Self {
            rx,
            held: None,
            disconnected: false,
            delivered: 0,
        }
    }

    /// Fixes dropped by the sender because the channel was full.
    pub fn dropped(&self) -> u64 {
        self.rx.dropped.load(Ordering::Relaxed)
    }

    /// Fixes handed to the filter.
    pub fn delivered(&self) -> u64 {
        self.delivered
    }
}

impl AidSource for SimGnssSource {
    fn poll(&mut self, t: f64, out: &mut Vec<Aid>) -> Result<(), SourceError> {
        loop {
            let aid = match self.held.take() {
                Some(a) => a,
                None => match self.rx.rx.try_recv() {
                    Ok(a) => a,
                    Err(TryRecvError::Empty) => return Ok(()),
                    Err(TryRecvError::Disconnected) => {
                        self.disconnected = true;
                        return Ok(());
                    }
                },
            };
            if aid.t_arrival() <= t {
                out.push(aid);
                self.delivered += 1;
            } else {
                self.held = Some(aid);
                return Ok(());
            }
        }
    }

    fn describe(&self) -> String {
        "gnss sim".to_owned()
    }

    fn ended(&self) -> bool {
        self.disconnected && self.held.is_none()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_builtin_scenario_loads_and_is_extended_to_rest() {
        let cfg = SimImuConfig::default();
        let (s, _) = cfg.scenario().unwrap();
        let plain = Scenario::from_toml(BUILTIN_SCENARIO, "x", "drive15").unwrap();
        // drive15 ends at rest: only the static segment is added.
        assert_eq!(s.segments.len(), plain.segments.len() + 1);
        assert_eq!(
            s.duration() - plain.duration(),
            DEFAULT_REST_DURATION_S,
            "rest appended"
        );
        let end = SimImuConfig {
            at_end: AtEnd::End,
            ..cfg
        };
        assert_eq!(end.scenario().unwrap().0.segments, plain.segments);
    }

    #[test]
    fn a_scenario_ending_in_motion_decelerates_to_rest() {
        let mut s = Scenario::from_toml(BUILTIN_SCENARIO, "x", "drive15").unwrap();
        s.segments.truncate(3); // static, accelerate to 10 m/s, hold
        extend_with_rest(&mut s, 100.0);
        // The profile accepts the static segment only if the vehicle is at rest by then.
        let p = crate::sim::MotionProfile::new(s.motion_start(), &s.segments).unwrap();
        assert!(p.at(p.t_end()).speed.abs() < 1e-9);
        // The deceleration peaks at 1 m/s^2 at most.
        let t_dec = s.segments[..3].iter().map(|g| g.duration()).sum::<f64>();
        let max_decel = (0..1000)
            .map(|i| p.at(t_dec + 0.012 * i as f64).accel.abs())
            .fold(0.0, f64::max);
        assert!(max_decel <= 1.0 + 1e-12, "{max_decel}");
    }

    #[test]
    fn config_keys_and_defaults() {
        let c: SimImuConfig = toml::from_str("").unwrap();
        assert_eq!(c, SimImuConfig::default());
        let c: SimImuConfig =
            toml::from_str("speed = 2\noutput = \"rates\"\nat_end = \"end\"").unwrap();
        assert_eq!(
            (c.speed, c.output, c.at_end),
            (2.0, SimOutput::Rates, AtEnd::End)
        );
        assert!(toml::from_str::<SimImuConfig>("sped = 2").is_err());
        assert!(toml::from_str::<SimGnssConfig>("queue = 2").is_err());
    }

    #[test]
    fn a_huge_gnss_queue_is_refused_by_the_check_and_clamped_by_the_channel() {
        // The source_configs fuzz input: `bounded(10^18)` was a capacity-overflow panic.
        let c: SimGnssConfig = toml::from_str("queue_capacity = 1000000000000000000").unwrap();
        let e = c.check().unwrap_err();
        assert!(e.contains("queue_capacity"), "{e}");
        let (tx, rx) = c.channel();
        let src = SimGnssSource::new(rx);
        let fix = Aid::Altitude {
            t: 0.0,
            t_arrival: 0.0,
            h_m: 0.0,
            sigma_m: 1.0,
        };
        for _ in 0..=MAX_QUEUE_CAPACITY {
            tx.send(fix);
        }
        // The channel holds exactly the largest capacity: the one fix beyond is dropped.
        assert_eq!(src.dropped(), 1);
        assert!(SimGnssConfig::default().check().is_ok());
    }
}
