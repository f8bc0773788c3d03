//! The linear error-state model.
