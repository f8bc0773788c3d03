//! Where the replay driver puts each epoch's solution.

use std::io::Write;

use crate::formats::{NavWriter, WriteError};
use crate::mech::NavState;

/// A consumer of items (solutions, filtered epochs), one per epoch, in time order.
pub trait Sink<T> {
    /// Takes one item.
    fn write(&mut self, item: &T) -> Result<(), WriteError>;

    /// Called once after the last item (flushes files).
    fn finish(&mut self) -> Result<(), WriteError>;
}

/// A consumer of navigation solutions.
pub trait NavSink: Sink<NavState> {}

impl<S: Sink<NavState> + ?Sized> NavSink for S {}

impl<W: Write> Sink<NavState> for NavWriter<W> {
    #[inline]
    fn write(&mut self, s: &NavState) -> Result<(), WriteError> {
        self.write_state(s)
    }

    fn finish(&mut self) -> Result<(), WriteError> {
        self.flush()
    }
}

/// Collects the items in memory (tests, analysis).
impl<T: Copy> Sink<T> for Vec<T> {
    #[inline]
    fn write(&mut self, s: &T) -> Result<(), WriteError> {
        self.push(*s);
        Ok(())
    }

    fn finish(&mut self) -> Result<(), WriteError> {
        Ok(())
    }
}

impl<T, S: Sink<T> + ?Sized> Sink<T> for &mut S {
    #[inline]
    fn write(&mut self, s: &T) -> Result<(), WriteError> {
        (**self).write(s)
    }

    fn finish(&mut self) -> Result<(), WriteError> {
        (**self).finish()
    }
}

impl<T, S: Sink<T> + ?Sized> Sink<T> for Box<S> {
    #[inline]
    fn write(&mut self, s: &T) -> Result<(), WriteError> {
        (**self).write(s)
    }

    fn finish(&mut self) -> Result<(), WriteError> {
        (**self).finish()
    }
}
