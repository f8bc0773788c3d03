//! The aided-navigation error-state Kalman filter.

pub mod nominal;
pub mod records;
pub mod sensors;
pub mod update;
