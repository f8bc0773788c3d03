//! A source iterator run on its own thread, so that reading and parsing overlap with the
//! navigation and the writing (the replay's throughput on a 2-core machine).
//!
//! The reader thread fills batches of items and sends them over a bounded channel: one
//! allocation and one channel operation per batch of 1024 items, none per item.

use std::sync::mpsc::{Receiver, SyncSender, sync_channel};
use std::thread::JoinHandle;

/// Items per batch.
const BATCH: usize = 1024;
/// Batches in flight (bounds the memory use and the read-ahead).
const IN_FLIGHT: usize = 8;

/// An iterator whose items are produced by another iterator on a background thread.
///
/// Items arrive in the order the inner iterator produced them. If the reader thread panics,
/// the panic is resumed in the consumer when the stream ends (never a silently short stream).
/// Dropping the `Threaded` early stops the reader at its next batch.
#[derive(Debug)]
pub struct Threaded<T> {
    full: Receiver<Vec<T>>,
    current: std::vec::IntoIter<T>,
    handle: Option<JoinHandle<()>>,
}

impl<T: Send + 'static> Threaded<T> {
    /// Starts a thread that runs `iter` to its end.
    pub fn spawn<I>(iter: I) -> std::io::Result<Self>
    where
        I: IntoIterator<Item = T> + Send + 'static,
    {
        let (full_tx, full_rx): (SyncSender<Vec<T>>, _) = sync_channel(IN_FLIGHT);
        let handle = std::thread::Builder::new()
            .name("navd-reader".into())
            .spawn(move || {
                let mut it = iter.into_iter();
                loop {
                    let mut batch = Vec::with_capacity(BATCH);
                    batch.extend(it.by_ref().take(BATCH));
                    let last = batch.len() < BATCH;
                    if full_tx.send(batch).is_err() || last {
                        return;
                    }
                }
            })?;
        Ok(Self {
            full: full_rx,
            current: Vec::new().into_iter(),
            handle: Some(handle),
        })
    }
}

impl<T> Iterator for Threaded<T> {
    type Item = T;

    #[inline]
    fn next(&mut self) -> Option<T> {
        loop {
            if let Some(x) = self.current.next() {
                return Some(x);
            }
            match self.full.recv() {
                Ok(batch) => self.current = batch.into_iter(),
                Err(_) => {
                    if let Some(h) = self.handle.take()
                        && let Err(panic) = h.join()
                    {
                        std::panic::resume_unwind(panic);
                    }
                    return None;
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn yields_every_item_in_order() {
        let n = 10 * BATCH + 7;
        let v: Vec<usize> = Threaded::spawn(0..n).unwrap().collect();
        assert_eq!(v, (0..n).collect::<Vec<_>>());
        let v: Vec<usize> = Threaded::spawn(0..BATCH).unwrap().collect();
        assert_eq!(v.len(), BATCH);
        assert_eq!(Threaded::spawn(0..0usize).unwrap().count(), 0);
    }

    #[test]
    fn early_drop_does_not_hang() {
        let mut t = Threaded::spawn(0..usize::MAX).unwrap();
        assert_eq!(t.next(), Some(0));
        drop(t);
    }

    #[test]
    #[should_panic(expected = "reader failed")]
    fn reader_panic_reaches_the_consumer() {
        let it = (0..3 * BATCH).map(|i| {
            if i == BATCH + 5 {
                panic!("reader failed")
            } else {
                i
            }
        });
        let _ = Threaded::spawn(it).unwrap().count();
    }
}
