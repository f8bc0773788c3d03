//! Pipelining the replay over threads: [`Threaded`] runs the source iterator (reading and
//! parsing) on its own thread, [`ThreadedSink`] runs a sink (formatting and writing) on its own
//! thread, so that both overlap with the navigation, which stays sequential on the calling
//! thread.
//!
//! Items travel in batches of 1024 over bounded channels: one channel operation per batch, none
//! per item. The sink's thread sends its emptied batches back, so after the first few the
//! solution batches are reused, not allocated (a fresh megabyte per batch costs page faults).

use std::sync::mpsc::{Receiver, SyncSender, sync_channel};
use std::thread::JoinHandle;

use super::sink::Sink;
use crate::formats::WriteError;
use crate::mech::NavState;

/// Items per batch (at most).
const BATCH: usize = 1024;
/// Bytes per batch, at most: a batch should still be in the cache when the other thread reads
/// it (a filtered epoch is about 1 KB, so 1024 of them would not be).
const BATCH_BYTES: usize = 64 * 1024;

/// Items per batch for items of type `T`: [`BATCH`], or fewer for large items.
const fn batch_len<T>() -> usize {
    let n = BATCH_BYTES
        / (if size_of::<T>() == 0 {
            1
        } else {
            size_of::<T>()
        });
    if n < 16 {
        16
    } else if n > BATCH {
        BATCH
    } else {
        n
    }
}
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
                    let n = batch_len::<T>();
                    let mut batch = Vec::with_capacity(n);
                    batch.extend(it.by_ref().take(n));
                    let last = batch.len() < n;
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

/// A [`Sink`] whose writes happen on a background thread.
///
/// Solutions are collected in batches and handed to the inner sink on its own thread, in
/// order. A write error of the inner sink stops that thread; it is returned by the next
/// [`Sink::write`] that sends a batch, or by [`Sink::finish`]. Dropping the sink without
/// `finish` still writes everything and waits for the thread (errors are then lost).
#[derive(Debug)]
pub struct ThreadedSink<S, T = NavState> {
    tx: Option<SyncSender<Vec<T>>>,
    /// Emptied batches coming back from the writer thread.
    spare: Receiver<Vec<T>>,
    batch: Vec<T>,
    handle: Option<JoinHandle<Result<S, WriteError>>>,
    inner: Option<S>,
}

impl<T: Copy + Send + 'static, S: Sink<T> + Send + 'static> ThreadedSink<S, T> {
    /// Starts the writing thread around `inner`.
    pub fn spawn(mut inner: S) -> std::io::Result<Self> {
        let (tx, rx) = sync_channel::<Vec<T>>(IN_FLIGHT);
        let (spare_tx, spare) = sync_channel::<Vec<T>>(IN_FLIGHT + 1);
        let handle = std::thread::Builder::new()
            .name("navd-writer".into())
            .spawn(move || {
                for mut batch in rx {
                    for s in &batch {
                        inner.write(s)?;
                    }
                    batch.clear();
                    // Full or closed: the batch is simply dropped.
                    let _ = spare_tx.try_send(batch);
                }
                inner.finish()?;
                Ok(inner)
            })?;
        Ok(Self {
            tx: Some(tx),
            spare,
            batch: Vec::with_capacity(batch_len::<T>()),
            handle: Some(handle),
            inner: None,
        })
    }

    /// The inner sink, after a successful [`Sink::finish`].
    pub fn into_inner(mut self) -> Option<S> {
        self.inner.take()
    }

    /// Waits for the thread; its error if it stopped on one.
    fn join(&mut self) -> Result<(), WriteError> {
        self.tx = None;
        if let Some(h) = self.handle.take() {
            match h.join() {
                Ok(Ok(inner)) => self.inner = Some(inner),
                Ok(Err(e)) => return Err(e),
                Err(panic) => std::panic::resume_unwind(panic),
            }
        }
        Ok(())
    }

    fn send(&mut self) -> Result<(), WriteError> {
        let next = self
            .spare
            .try_recv()
            .unwrap_or_else(|_| Vec::with_capacity(batch_len::<T>()));
        let batch = std::mem::replace(&mut self.batch, next);
        let sent = match &self.tx {
            Some(tx) => tx.send(batch).is_ok(),
            None => false,
        };
        if sent {
            Ok(())
        } else {
            // The thread has stopped: on a write error, which `join` returns.
            self.join()?;
            Err(WriteError {
                file: "(threaded sink)".into(),
                source: std::io::Error::other("the writer thread has already finished"),
            })
        }
    }
}

impl<T: Copy + Send + 'static, S: Sink<T> + Send + 'static> Sink<T> for ThreadedSink<S, T> {
    #[inline]
    fn write(&mut self, s: &T) -> Result<(), WriteError> {
        self.batch.push(*s);
        if self.batch.len() >= batch_len::<T>() {
            self.send()?;
        }
        Ok(())
    }

    fn finish(&mut self) -> Result<(), WriteError> {
        if !self.batch.is_empty() && self.tx.is_some() {
            self.send()?;
        }
        self.join()
    }
}

impl<S, T> Drop for ThreadedSink<S, T> {
    fn drop(&mut self) {
        if let Some(tx) = self.tx.take() {
            let batch = std::mem::take(&mut self.batch);
            let _ = tx.send(batch);
        }
        if let Some(h) = self.handle.take() {
            let _ = h.join();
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

    fn state(t: f64) -> NavState {
        NavState {
            t,
            pos: crate::earth::Geodetic::from_degrees(45.0, 7.0, 0.0),
            v_n: nalgebra::Vector3::zeros(),
            q_b_n: nalgebra::UnitQuaternion::identity(),
        }
    }

    #[test]
    fn threaded_sink_writes_everything_in_order() {
        let mut sink = ThreadedSink::spawn(Vec::<NavState>::new()).unwrap();
        let n = 3 * BATCH + 11;
        for k in 0..n {
            sink.write(&state(k as f64)).unwrap();
        }
        sink.finish().unwrap();
        let v = sink.into_inner().unwrap();
        assert_eq!(v.len(), n);
        assert!(v.iter().enumerate().all(|(k, s)| s.t == k as f64));
    }

    /// A sink failing at its 5th write.
    struct Failing(usize);
    impl Sink<NavState> for Failing {
        fn write(&mut self, _: &NavState) -> Result<(), WriteError> {
            self.0 += 1;
            if self.0 >= 5 {
                return Err(WriteError {
                    file: "full.csv".into(),
                    source: std::io::Error::other("disk full"),
                });
            }
            Ok(())
        }
        fn finish(&mut self) -> Result<(), WriteError> {
            Ok(())
        }
    }

    #[test]
    fn threaded_sink_reports_the_inner_error() {
        let mut sink = ThreadedSink::spawn(Failing(0)).unwrap();
        let mut err = None;
        for k in 0..20 * BATCH {
            if let Err(e) = sink.write(&state(k as f64)) {
                err = Some(e);
                break;
            }
        }
        let e = match err {
            Some(e) => e,
            None => sink.finish().unwrap_err(),
        };
        let m = e.to_string();
        assert!(m.contains("full.csv") && m.contains("disk full"), "{m}");
    }
}
