//! The daemon's configuration for a latency run: the IMU from iceoryx2 at the producer's rate
//! (with a datasheet for the filter's model), no GNSS, the run's own service prefix, and the
//! waiting mode, CPUs and priority of the run on navd's threads: the waiting mode on the ingest
//! and mechanization threads (the two threads on the measured path; the aiding thread blocks
//! as usual), the priority on all three, and each thread's CPU (`[threads.<name>] cpu`) from
//! `--cpu-navd-threads` or, for the threads it does not name, `--cpu-navd`.

use std::str::FromStr;

use serde::Serialize;

use super::HopWait;
use crate::ipc::{IpcSettings, Overflow, PubSubSettings};

/// The CPU of each of navd's threads (`--cpu-navd-threads ingest=2,mech=3,aiding=4`); a
/// thread not named is pinned as `--cpu-navd` says (or not at all).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize)]
pub struct NavdCpus {
    /// The ingest thread (`navd-ingest`).
    pub ingest: Option<usize>,
    /// The mechanization thread (`navd-mech`).
    pub mechanization: Option<usize>,
    /// The aiding thread (`navd-aiding`).
    pub aiding: Option<usize>,
}

impl NavdCpus {
    /// The CPU of the ingest, mechanization and aiding threads (in that order, the order of
    /// navd's `[threads.*]`): each thread's own, else `all` (`--cpu-navd`).
    pub fn resolve(&self, all: Option<usize>) -> [Option<usize>; 3] {
        [self.ingest, self.mechanization, self.aiding].map(|c| c.or(all))
    }

    /// True if no thread is named.
    pub fn is_empty(&self) -> bool {
        *self == Self::default()
    }
}

impl FromStr for NavdCpus {
    type Err = String;

    /// `NAME=CPU[,NAME=CPU...]` with the names `ingest`, `mech` (or `mechanization`) and
    /// `aiding`, each at most once.
    fn from_str(text: &str) -> Result<Self, String> {
        let mut cpus = Self::default();
        for part in text.split(',') {
            let (name, cpu) = part.split_once('=').ok_or_else(|| {
                format!("`{part}`: expected NAME=CPU (names: ingest, mech, aiding)")
            })?;
            let cpu: usize = cpu
                .trim()
                .parse()
                .map_err(|_| format!("`{part}`: the CPU must be a number (0-based)"))?;
            let slot = match name.trim() {
                "ingest" => &mut cpus.ingest,
                "mech" | "mechanization" => &mut cpus.mechanization,
                "aiding" => &mut cpus.aiding,
                other => {
                    return Err(format!(
                        "`{other}`: unknown thread (ingest, mech or aiding)"
                    ));
                }
            };
            if slot.replace(cpu).is_some() {
                return Err(format!("`{}` given twice", name.trim()));
            }
        }
        Ok(cpus)
    }
}

/// The scheduling of navd's threads in a run.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct NavdThreads {
    /// How the ingest and mechanization threads wait.
    pub wait: HopWait,
    /// The CPU of the ingest, mechanization and aiding threads ([`NavdCpus::resolve`]).
    pub cpus: [Option<usize>; 3],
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
    for ((name, wait), cpu) in [
        ("ingest", Some(threads.wait)),
        ("mechanization", Some(threads.wait)),
        ("aiding", None),
    ]
    .into_iter()
    .zip(threads.cpus)
    {
        t.push_str(&format!("[threads.{name}]\n"));
        if let Some(w) = wait {
            t.push_str(&format!(
                "wait = \"{}\"\nspin_us = {}\n",
                w.name(),
                w.spin_us
            ));
        }
        if let Some(cpu) = cpu {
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
            cpus: [Some(1), Some(1), Some(1)],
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
        assert_eq!(aiding.cpu, Some(1));
    }

    #[test]
    fn each_thread_gets_its_own_cpu_and_the_others_that_of_cpu_navd() {
        let cpus: NavdCpus = "ingest=2,mech=3".parse().unwrap();
        assert_eq!(cpus.resolve(None), [Some(2), Some(3), None]);
        assert_eq!(cpus.resolve(Some(0)), [Some(2), Some(3), Some(0)]);
        let threads = NavdThreads {
            wait: HopWait {
                kind: WaitKind::Spin,
                spin_us: 50,
            },
            cpus: "aiding=4,mechanization=3,ingest=2"
                .parse::<NavdCpus>()
                .unwrap()
                .resolve(Some(0)),
            rt_priority: None,
        };
        let text = navd_config(&run_settings("lat-test/navd", None), 1000.0, &threads);
        let cfg = DaemonConfig::parse(&text, "navd.toml").unwrap();
        let got: Vec<Option<usize>> = cfg.threads.iter().map(|t| t.cpu).collect();
        assert_eq!(got, [Some(2), Some(3), Some(4)]);
        assert!(cfg.threads.iter().all(|t| t.rt_priority.is_none()));
        // Without any: unpinned.
        assert_eq!(NavdCpus::default().resolve(None), [None; 3]);
    }

    #[test]
    fn bad_thread_cpu_lists_are_refused() {
        for bad in [
            "",
            "ingest",
            "ingest=x",
            "ingest=-1",
            "gnss=1",
            "ingest=1,ingest=2",
            "mech=1,mechanization=2",
        ] {
            assert!(bad.parse::<NavdCpus>().is_err(), "{bad:?} accepted");
        }
    }
}
