//! Helpers shared by the simulator tests.
#![allow(dead_code)]

use std::path::PathBuf;

use navd::imu::{ImuIncrement, ImuLimits, IncrementBuilder};
use navd::mech::{AnyMech, MechKind, Mechanization};
use navd::sim::{Scenario, Simulator};
use navd::units::rad_to_deg;

/// A file under the repository's `config/sim/`.
pub fn config(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("config/sim")
        .join(name)
}

/// A scenario from `config/sim/`.
pub fn scenario(name: &str) -> Scenario {
    Scenario::from_file(&config(name)).unwrap_or_else(|e| panic!("{e}"))
}

/// A scenario from TOML text.
pub fn scenario_str(text: &str) -> Scenario {
    Scenario::from_toml(text, "<test>", "test").unwrap_or_else(|e| panic!("{e}"))
}

/// A fresh, empty directory for a test's output.
pub fn out_dir(name: &str) -> PathBuf {
    let d = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join(name);
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// Largest errors of a mechanization against the truth over a run.
#[derive(Debug, Clone, Copy, Default)]
pub struct MaxErrors {
    /// Position (m), norm of the NED error.
    pub pos_m: f64,
    /// Velocity (m/s), norm.
    pub vel_mps: f64,
    /// Attitude (deg), norm of the rotation-vector error.
    pub att_deg: f64,
    /// Epochs compared.
    pub epochs: u64,
}

/// Which IMU output drives the mechanization.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Input {
    /// The simulator's increments, stepped directly.
    Increments,
    /// The simulator's rates, through `IncrementBuilder` (trapezoidal integration).
    Rates,
}

/// Runs mechanization `kind` on the simulator output of `scenario` from the true initial
/// state, and returns the largest errors against the truth at every epoch.
pub fn mech_errors(scenario: &Scenario, kind: MechKind, input: Input) -> MaxErrors {
    let mut sim = Simulator::new(scenario).unwrap();
    let first = sim.next_epoch().unwrap();
    let mut mech = AnyMech::new(kind, &first.truth.nav_state());
    let mut builder = IncrementBuilder::new(ImuLimits::default());
    builder.push(&first.rates).unwrap();
    let mut t_prev = first.truth.t;
    let mut m = MaxErrors::default();
    for e in sim {
        let inc = match input {
            Input::Increments => {
                let s = e.increment.unwrap();
                ImuIncrement {
                    t: s.t,
                    dt: s.t - t_prev,
                    dtheta_b: s.gyro,
                    dv_b: s.accel,
                }
            }
            Input::Rates => builder.push(&e.rates).unwrap().unwrap(),
        };
        t_prev = e.truth.t;
        mech.step(&inc);
        let err = mech.state().error_to(&e.truth.nav_state());
        m.pos_m = m.pos_m.max(err.dr_n.norm());
        m.vel_mps = m.vel_mps.max(err.dv_n.norm());
        m.att_deg = m.att_deg.max(rad_to_deg(err.phi_n.norm()));
        m.epochs += 1;
    }
    m
}
