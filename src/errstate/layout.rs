//! Named slots of the error-state vector. Each slot is three elements long.

/// Position error `dr_n` (north, east, down; m).
pub const POS: usize = 0;
/// Velocity error `dv_n` (m/s).
pub const VEL: usize = 3;
/// Attitude error `phi_n` (rad).
pub const ATT: usize = 6;
/// Accelerometer bias error (m/s^2).
pub const BA: usize = 9;
/// Gyro bias error (rad/s).
pub const BG: usize = 12;
/// Accelerometer scale-factor error (dimensionless), 21-state model only.
pub const SA: usize = 15;
/// Gyro scale-factor error (dimensionless), 21-state model only.
pub const SG: usize = 18;

/// Human-readable names of the slots, in order, for reports and CSV headers.
pub const SLOT_NAMES: [&str; 7] = [
    "pos",
    "vel",
    "att",
    "bias_acc",
    "bias_gyro",
    "sf_acc",
    "sf_gyro",
];

/// Axis suffixes of the navigation-frame slots (POS, VEL, ATT) and of the body-frame ones.
pub const NAV_AXES: [&str; 3] = ["n", "e", "d"];
/// Axis suffixes of the body-frame (sensor) slots.
pub const BODY_AXES: [&str; 3] = ["x", "y", "z"];

/// The name of state element `i`, e.g. `pos_n`, `bias_gyro_z`.
pub fn state_name(i: usize) -> String {
    let slot = i / 3;
    let axes = if slot < 3 { NAV_AXES } else { BODY_AXES };
    format!("{}_{}", SLOT_NAMES[slot], axes[i % 3])
}

/// Display unit of state element `i` at the edges (CSV columns, plots): the suffix and the
/// factor from SI. Angles in degrees, gyro biases in deg/h, accelerometer biases in mg, scale
/// factors in ppm.
pub fn display_unit(i: usize) -> (&'static str, f64) {
    match i / 3 {
        0 => ("m", 1.0),
        1 => ("mps", 1.0),
        2 => ("deg", crate::units::rad_to_deg(1.0)),
        3 => ("mg", crate::units::m_per_s2_to_mg(1.0)),
        4 => ("deg_per_h", crate::units::rad_per_s_to_deg_per_h(1.0)),
        _ => ("ppm", crate::units::ratio_to_ppm(1.0)),
    }
}
