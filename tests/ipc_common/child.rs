//! Child processes of the tests that never outlive a failed test.

use std::process::Child;

/// A child process that is killed (and reaped) if the guard is dropped before
/// [`Guard::take`], e.g. when an assertion fails while it runs.
pub struct Guard(Option<Child>);

impl Guard {
    pub fn new(child: Child) -> Self {
        Self(Some(child))
    }

    pub fn get(&mut self) -> &mut Child {
        self.0.as_mut().expect("not taken")
    }

    /// The child, no longer guarded (to wait for it).
    pub fn take(mut self) -> Child {
        self.0.take().expect("not taken")
    }
}

impl Drop for Guard {
    fn drop(&mut self) {
        if let Some(c) = &mut self.0 {
            let _ = c.kill();
            let _ = c.wait();
        }
    }
}
