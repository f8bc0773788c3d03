//! The truth simulator behind `navd-sim`: the data a real IMU and GNSS receiver would produce
//! along a known, car-like trajectory.
//!
//! Layers, from the physics up:
//! - [`pulse`], [`profile`]: the commanded motion, closed-form smooth functions of time built
//!   from motion segments (`static`, `accelerate`, `turn`, `climb`, `hold`);
//! - [`trajectory`]: the exact kinematics (`v_n`, attitude, `w_ib_b`, `f_b`) and the RK4
//!   position integration;
//! - [`imu_errors`], [`gnss`]: the sensor error models and the GNSS fixes of the antenna;
//! - [`vibration`], [`stamps`]: engine and road vibration of the IMU input, jitter of its
//!   stamps;
//! - [`simulator`]: the generator, [`Simulator::next_epoch`] returning one [`SimEpoch`] (truth,
//!   measured rates and increments, bias, any GNSS fix due) per IMU epoch, so that the same core
//!   can feed a live daemon;
//! - [`output`]: the files (`truth.csv`, `imu.csv`, ...), layered on the generator;
//! - [`scenario`]: the validated configuration, loaded from TOML ([`scenario::schema`]).

pub mod gnss;
pub mod imu_errors;
pub mod output;
pub mod profile;
pub mod pulse;
pub mod scenario;
pub mod simulator;
pub mod stamps;
pub mod trajectory;
pub mod vibration;

pub use gnss::GnssGenerator;
pub use imu_errors::{ImuBias, ImuErrorGenerator, RealisedImuErrors, RealisedTriad};
pub use output::{OutputError, RunSummary, SimWriter, run_to_dir};
pub use profile::{Command, MotionProfile, MotionStart, SegmentCommand};
pub use scenario::{GnssConfig, ImuConfig, Outage, Scenario, ScenarioError, StartState};
pub use simulator::{SimEpoch, SimError, Simulator};
pub use stamps::{StampConfig, StampJitter};
pub use trajectory::{Truth, truth_at};
pub use vibration::{VibrationConfig, VibrationGenerator, VibrationSample};
