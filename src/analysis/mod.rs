//! Analysis tools behind `navd-analyze`: covariance (linear-model simulation) analysis and
//! plotting helpers.

pub mod covariance;
pub mod observability;
pub mod plot;
