//! The Earth model: WGS-84 ellipsoid, coordinates, frame rotations, rotation rates and gravity.
//!
//! One implementation of each formula lives here; the mechanizations, the error model, the
//! simulator and the tools all call these functions.

pub mod frames;
pub mod geodetic;
pub mod gravity;
pub mod rates;
pub mod wgs84;

pub use frames::{TangentFrame, c_e_n, c_n_e};
pub use geodetic::{Geodetic, Radii, ecef_to_geodetic, geodetic_to_ecef, radii};
pub use gravity::{
    gravitation_central, gravitation_gradient_central, gravitation_j2, gravity_e,
    gravity_from_gravitation, gravity_n, normal_gravity, normal_gravity_height_gradient,
};
pub use rates::{earth_rate_e, earth_rate_n, transport_rate_n};
