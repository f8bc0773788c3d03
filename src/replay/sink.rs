//! Where the replay driver puts each epoch's solution.

use std::io::Write;

use crate::formats::{NavWriter, WriteError};
use crate::mech::NavState;

/// A consumer of navigation solutions, one per epoch, in time order.
pub trait NavSink {
    /// Takes one solution.
    fn write(&mut self, s: &NavState) -> Result<(), WriteError>;

    /// Called once after the last solution (flushes files).
    fn finish(&mut self) -> Result<(), WriteError>;
}

impl<W: Write> NavSink for NavWriter<W> {
    #[inline]
    fn write(&mut self, s: &NavState) -> Result<(), WriteError> {
        self.write_state(s)
    }

    fn finish(&mut self) -> Result<(), WriteError> {
        self.flush()
    }
}

/// Collects the solutions in memory (tests, analysis).
impl NavSink for Vec<NavState> {
    #[inline]
    fn write(&mut self, s: &NavState) -> Result<(), WriteError> {
        self.push(*s);
        Ok(())
    }

    fn finish(&mut self) -> Result<(), WriteError> {
        Ok(())
    }
}

impl<S: NavSink + ?Sized> NavSink for &mut S {
    #[inline]
    fn write(&mut self, s: &NavState) -> Result<(), WriteError> {
        (**self).write(s)
    }

    fn finish(&mut self) -> Result<(), WriteError> {
        (**self).finish()
    }
}
