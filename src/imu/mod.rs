//! IMU data: samples as delivered (rates or increments), their conversion to the increments the
//! mechanization integrates, input checks, and the instrument error models.

pub mod error_model;
pub mod sample;
pub mod stationary;

pub use error_model::{AccelErrorSpec, GyroErrorSpec, ImuErrorSpec, ImuErrors, SensorErrors};
pub use sample::{ImuIncrement, ImuLimits, ImuSample, IncrementBuilder, SampleError, SampleKind};
