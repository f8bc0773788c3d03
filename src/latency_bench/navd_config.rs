//! The daemon's configuration for a latency run: the IMU from iceoryx2 at the producer's rate
//! (with a datasheet for the filter's model), no GNSS, the run's own service prefix, and the
//! waiting mode, CPU and priority of the run on the ingest and mechanization threads (the
//! two threads on the measured path; the aiding thread gets the CPU and priority too, and
//! blocks as usual).

use super::HopWait;
use crate::ipc::{IpcSettings, Overflow, PubSubSettings};

/// The scheduling of navd's threads in a run.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct NavdThreads {
    /// How the ingest and mechanization threads wait.
    pub wait: HopWait,
    /// Pin every thread to this CPU.
    pub cpu: Option<usize>,
    /// `SCHED_FIFO` priority of every thread.
    pub rt_priority: Option<i32>,
}

/// The IMU model the filter is given (a tactical-grade datasheet; the IMU at rest is
/// error-free, so the model only sets the filter's noise).
const IMU_MODEL: &str = "[imu.gyro]\nbias_deg_per_h = 5.0\narw_deg_per_sqrt_h = 0.25\n\
bias_instability_deg_per_h = 3.5\nbias_correlation_time_s = 100.0\n\
[imu.accel]\nbias_mg = 2.0\nvrw_m_per_s_per_sqrt_h = 0.03\n";

/// The TOML text of navd's configuration.
///
/// `imu_silence_periods` is one second's worth of samples, so that a hiccup of the producer
/// on a loaded machine does not make navd declare the IMU lost during the run.
/// The services are those of `ipc` (its prefix and its `imu` and `solution` tables).
pub fn navd_config(ipc: &IpcSettings, rate_hz: f64, threads: &NavdThreads) -> String {
    let mut t = String::new();
    t.push_str("# written by navd-latency for one run\n");
    t.push_str(&format!(
        "[daemon]\nimu_silence_periods = {:.1}\nstatus_period_s = 1.0\nlog = \"info\"\n\n",
        rate_hz.max(3.0)
    ));
    for (name, wait) in [
        ("ingest", Some(threads.wait)),
        ("mechanization", Some(threads.wait)),
        ("aiding", None),
    ] {
        t.push_str(&format!("[threads.{name}]\n"));
        if let Some(w) = wait {
            t.push_str(&format!(
                "wait = \"{}\"\nspin_us = {}\n",
                w.name(),
                w.spin_us
            ));
        }
        if let Some(cpu) = threads.cpu {
            t.push_str(&format!("cpu = {cpu}\n"));
        }
        if let Some(p) = threads.rt_priority {
            t.push_str(&format!("rt_priority = {p}\n"));
        }
    }
    t.push_str(&format!("\n[ipc]\nprefix = \"{}\"\n", ipc.prefix));
    t.push_str(&pubsub_table("imu", &ipc.imu));
    t.push_str(&pubsub_table("solution", &ipc.solution));
    t.push('\n');
    t.push_str(&format!(
        "[imu]\nsource = \"iceoryx2\"\nrate_hz = {rate_hz:?}\n{IMU_MODEL}\n"
    ));
    t.push_str("[gnss]\nsource = \"none\"\n");
    t
}

fn pubsub_table(topic: &str, s: &PubSubSettings) -> String {
    let overflow = match s.overflow {
        Overflow::DiscardOldest => "discard_oldest",
        Overflow::DiscardNewest => "discard_newest",
    };
    format!(
        "[ipc.{topic}]\nsubscriber_buffer = {}\nhistory = {}\nmax_publishers = {}\n\
         max_subscribers = {}\nmax_nodes = {}\noverflow = \"{overflow}\"\n",
        s.subscriber_buffer, s.history, s.max_publishers, s.max_subscribers, s.max_nodes
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::daemon::config::DaemonConfig;
    use crate::daemon::wait::WaitKind;
    use crate::latency_bench::run_settings;

    #[test]
    fn the_daemon_accepts_the_configuration_and_reads_back_the_run_settings() {
        let threads = NavdThreads {
            wait: HopWait {
                kind: WaitKind::Hybrid,
                spin_us: 70,
            },
            cpu: Some(1),
            rt_priority: Some(80),
        };
        let ipc = run_settings("lat-test/navd", Some(1000));
        let text = navd_config(&ipc, 2000.0, &threads);
        let cfg = DaemonConfig::parse(&text, "navd.toml").unwrap();
        // Every service as the helper processes open them.
        assert_eq!(cfg.ipc, ipc);
        assert_eq!(cfg.ipc.solution.subscriber_buffer, 1000);
        let [ingest, mech, aiding] = &cfg.threads;
        for t in [ingest, mech] {
            assert_eq!(t.wait, WaitKind::Hybrid);
            assert_eq!(t.spin_us, 70);
            assert_eq!(t.cpu, Some(1));
            assert_eq!(t.rt_priority, Some(80));
        }
        assert_eq!(aiding.wait, WaitKind::Block);
        assert_eq!(aiding.rt_priority, Some(80));
    }
}
