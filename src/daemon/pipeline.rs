//! Starting and stopping the three pipeline threads (ingest, mechanization, aiding) and the
//! queues between them:
//!
//! ```text
//!  IMU source --> [ingest] --imu queue--> [mechanization] --solution--> publisher
//!                                           |        ^
//!                                   records |        | corrections, filter view
//!                                           v        |
//!  aiding sources ------------------------> [aiding filter]
//! ```
//!
//! Every source and sink is made inside the thread that uses it (iceoryx2 ports are not
//! `Send`), by a factory closure; [`Pipeline::start`] returns once every thread has made its
//! part and is running, or with the first error.

use std::sync::Arc;
use std::sync::mpsc;
use std::thread::JoinHandle;
use std::time::Duration;

use crate::filter::config::AidingConfig;
use crate::filter::navigator::AnyAiding;
use crate::filter::nominal::{Nominal, NominalConfig};

use super::ingest::IngestParams;
use super::latency::{self, Reader};
use super::mech::{MechLatency, SolutionSink};
use super::rt::ThreadSettings;
use super::shared::Shared;
use super::source::{AidSource, ImuSource, SourceError};
use super::wait::{self, Wake};

/// Makes the IMU source, in the ingest thread.
pub type ImuFactory = Box<dyn FnOnce() -> Result<Box<dyn ImuSource>, SourceError> + Send>;
/// Makes the aiding sources, in the aiding thread.
pub type AidFactory = Box<dyn FnOnce() -> Result<Vec<Box<dyn AidSource>>, SourceError> + Send>;
/// Makes the solution publisher, in the mechanization thread.
pub type SinkFactory = Box<dyn FnOnce() -> Result<Box<dyn SolutionSink>, String> + Send>;

/// Queue capacities.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct QueueSizes {
    /// IMU samples from ingest to mechanization.
    pub imu: usize,
    /// Epoch records from mechanization to aiding.
    pub records: usize,
    /// Corrections from aiding to mechanization.
    pub corrections: usize,
}

/// What the pipeline runs.
pub struct PipelineSpec {
    /// IMU source factory.
    pub imu: ImuFactory,
    /// Aiding sources factory.
    pub aids: AidFactory,
    /// Solution publisher factory.
    pub sink: SinkFactory,
    /// Nominal navigator settings.
    pub nominal: NominalConfig,
    /// Filter settings.
    pub aiding: AidingConfig,
    /// Error states (15 or 21).
    pub states: usize,
    /// Ingest checks.
    pub ingest: IngestParams,
    /// Queue sizes.
    pub queues: QueueSizes,
    /// Publish every this many samples.
    pub solution_every: u64,
    /// The aiding thread's period when it waits for records.
    pub aiding_period: Duration,
    /// Lock-step (a recording as the IMU source, which has no real-time deadline): before
    /// each epoch the mechanization thread waits until the aiding thread has processed every
    /// record that can issue a correction due at it (`apply_delay_s` earlier; see
    /// [`super::mech`]). `None`: the threads never wait for each other.
    pub lockstep: Option<f64>,
    /// Scheduling of the ingest, mechanization and aiding threads.
    pub threads: [ThreadSettings; 3],
}

/// Why the pipeline could not start.
#[derive(Debug, thiserror::Error)]
pub enum StartError {
    /// A thread could not make its source or sink.
    #[error("{thread} thread: {message}")]
    Part {
        /// Which thread.
        thread: &'static str,
        /// What failed.
        message: String,
    },
    /// A thread could not be spawned.
    #[error("cannot spawn the {thread} thread: {source}")]
    Spawn {
        /// Which thread.
        thread: &'static str,
        /// The operating-system error.
        source: std::io::Error,
    },
}

/// The running pipeline.
pub struct Pipeline {
    /// The shared counters, flags and queues.
    pub shared: Arc<Shared>,
    /// Own-work latency of the mechanization thread (pop to publish).
    pub mech_latency: Reader,
    /// Arrival-to-publish latency.
    pub arrival_latency: Reader,
    handles: Vec<(&'static str, JoinHandle<()>)>,
    errors: mpsc::Receiver<(&'static str, String)>,
    /// Wakes the mechanization and aiding threads, so that a stop request does not wait for
    /// the end of their wait (up to 100 ms while the IMU is lost).
    wake: [Wake; 2],
}

impl Pipeline {
    /// Starts the threads; returns when all three run (or the first failure).
    pub fn start(spec: PipelineSpec) -> Result<Self, StartError> {
        let shared = Arc::new(Shared::new(
            spec.queues.imu,
            spec.queues.records,
            spec.queues.corrections,
            spec.solution_every,
        ));
        let [t_ingest, t_mech, t_aiding] = spec.threads;
        let (wake_mech, wait_mech) = wait::pair(t_mech.wait_mode());
        let (wake_aiding, wait_aiding) = wait::pair(t_aiding.wait_mode());
        let wake = [wake_mech.clone(), wake_aiding.clone()];
        let (own_rec, own_read) = latency::channel();
        let (arr_rec, arr_read) = latency::channel();
        // Each thread reports Ok once running, or its start-up error; later failures too.
        let (ready_tx, ready_rx) = mpsc::channel::<(&'static str, Result<(), String>)>();
        let (err_tx, err_rx) = mpsc::channel::<(&'static str, String)>();
        let mut handles = Vec::new();

        let spawn = |name: &'static str, f: Box<dyn FnOnce() + Send>| {
            std::thread::Builder::new()
                .name(format!("navd-{name}"))
                .spawn(f)
                .map_err(|source| StartError::Spawn {
                    thread: name,
                    source,
                })
        };

        // Aiding thread.
        {
            let shared = shared.clone();
            let ready = ready_tx.clone();
            let aiding_cfg = spec.aiding;
            let states = spec.states;
            let make = spec.aids;
            let period = spec.aiding_period;
            let wake_mech = spec.lockstep.map(|_| wake_mech.clone());
            handles.push((
                "aiding",
                spawn(
                    "aiding",
                    Box::new(move || {
                        t_aiding.apply("aiding");
                        let filter = AnyAiding::new(aiding_cfg, states, true);
                        match make() {
                            Ok(sources) => {
                                let _ = ready.send(("aiding", Ok(())));
                                super::aiding::run(
                                    filter,
                                    sources,
                                    shared,
                                    wait_aiding,
                                    period,
                                    wake_mech,
                                );
                            }
                            Err(e) => {
                                let _ = ready.send(("aiding", Err(e.to_string())));
                            }
                        }
                    }),
                )?,
            ));
        }
        // Mechanization thread.
        {
            let shared = shared.clone();
            let ready = ready_tx.clone();
            let nominal = Nominal::new(spec.nominal);
            let make = spec.sink;
            let lockstep = spec.lockstep;
            let latency = MechLatency {
                own: own_rec,
                arrival: arr_rec,
            };
            handles.push((
                "mechanization",
                spawn(
                    "mech",
                    Box::new(move || {
                        t_mech.apply("mechanization");
                        match make() {
                            Ok(mut sink) => {
                                let _ = ready.send(("mechanization", Ok(())));
                                super::mech::run(
                                    nominal,
                                    sink.as_mut(),
                                    shared,
                                    wait_mech,
                                    wake_aiding,
                                    latency,
                                    lockstep,
                                );
                            }
                            Err(e) => {
                                shared
                                    .mech_done
                                    .store(true, std::sync::atomic::Ordering::Release);
                                let _ = ready.send(("mechanization", Err(e)));
                            }
                        }
                    }),
                )?,
            ));
        }
        // Ingest thread.
        {
            let shared = shared.clone();
            let ready = ready_tx.clone();
            let err = err_tx.clone();
            let params = spec.ingest;
            let make = spec.imu;
            handles.push((
                "ingest",
                spawn(
                    "ingest",
                    Box::new(move || {
                        t_ingest.apply("ingest");
                        match make() {
                            Ok(source) => {
                                let _ = ready.send(("ingest", Ok(())));
                                if let Err(e) =
                                    super::ingest::run(source, shared.clone(), wake_mech, params)
                                {
                                    tracing::error!("IMU source failed: {e}");
                                    let _ = err.send(("ingest", e.to_string()));
                                    shared
                                        .imu_ended
                                        .store(true, std::sync::atomic::Ordering::Release);
                                }
                            }
                            Err(e) => {
                                let _ = ready.send(("ingest", Err(e.to_string())));
                            }
                        }
                    }),
                )?,
            ));
        }
        drop(ready_tx);
        let mut pipeline = Pipeline {
            shared,
            mech_latency: own_read,
            arrival_latency: arr_read,
            handles,
            errors: err_rx,
            wake,
        };
        for _ in 0..3 {
            match ready_rx.recv_timeout(Duration::from_secs(30)) {
                Ok((_, Ok(()))) => {}
                Ok((thread, Err(message))) => {
                    pipeline.stop();
                    return Err(StartError::Part { thread, message });
                }
                Err(_) => {
                    pipeline.stop();
                    return Err(StartError::Part {
                        thread: "pipeline",
                        message: "a thread did not start within 30 s".into(),
                    });
                }
            }
        }
        Ok(pipeline)
    }

    /// A failure reported by a running thread since the last call.
    pub fn failure(&self) -> Option<(&'static str, String)> {
        self.errors.try_recv().ok()
    }

    /// True when every thread has finished (the IMU source ended and everything was processed).
    pub fn finished(&self) -> bool {
        self.handles.iter().all(|(_, h)| h.is_finished())
    }

    /// Requests a stop, wakes the threads that may be parked and joins them.
    ///
    /// The mechanization and aiding threads park between their inputs (with their `block` or
    /// `hybrid` wait): they are woken here and see the stop flag at once. The ingest thread
    /// waits in its source for at most one sample period (at most 20 ms).
    pub fn stop(&mut self) {
        self.shared
            .stop
            .store(true, std::sync::atomic::Ordering::Release);
        for w in &self.wake {
            w.wake();
        }
        for (name, h) in self.handles.drain(..) {
            if h.join().is_err() {
                tracing::error!(thread = name, "thread panicked");
            }
        }
    }

    /// Joins the threads after they finished on their own (end of input).
    pub fn join(&mut self) {
        for (name, h) in self.handles.drain(..) {
            if h.join().is_err() {
                tracing::error!(thread = name, "thread panicked");
            }
        }
    }
}

impl Drop for Pipeline {
    fn drop(&mut self) {
        if !self.handles.is_empty() {
            self.stop();
        }
    }
}
