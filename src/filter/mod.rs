//! The aided-navigation error-state Kalman filter.

pub mod update;
