//! The output buffer shared by the writers: rows are formatted into one large byte buffer that
//! is handed to the underlying writer in big blocks, so a row costs no system call and no
//! allocation.

use std::io::Write;

use super::error::WriteError;

/// Size at which the buffer is written out (bytes).
const FLUSH_AT: usize = 1 << 20;

/// A byte buffer in front of a writer, with the file name for error messages.
///
/// Dropping it writes out what is buffered, ignoring errors (like `std::io::BufWriter`); call
/// [`BufferedOut::flush`] to see them.
#[derive(Debug)]
pub struct BufferedOut<W: Write> {
    /// `None` only after [`BufferedOut::into_inner`].
    inner: Option<W>,
    buf: Vec<u8>,
    file: String,
}

impl<W: Write> BufferedOut<W> {
    /// A buffer in front of `inner`; `file` names it in errors.
    pub fn new(inner: W, file: impl Into<String>) -> Self {
        Self {
            inner: Some(inner),
            buf: Vec::with_capacity(FLUSH_AT + 4096),
            file: file.into(),
        }
    }

    /// The buffer to append one row to; call [`BufferedOut::row_done`] after each row.
    #[inline]
    pub fn buf(&mut self) -> &mut Vec<u8> {
        &mut self.buf
    }

    /// Writes the buffer out once it is full.
    #[inline]
    pub fn row_done(&mut self) -> Result<(), WriteError> {
        if self.buf.len() >= FLUSH_AT {
            self.drain()?;
        }
        Ok(())
    }

    fn drain(&mut self) -> Result<(), WriteError> {
        let Some(inner) = self.inner.as_mut() else {
            return Ok(());
        };
        let r = inner.write_all(&self.buf);
        self.buf.clear();
        r.map_err(|source| self.error(source))
    }

    /// Writes everything buffered and flushes the underlying writer.
    pub fn flush(&mut self) -> Result<(), WriteError> {
        self.drain()?;
        match self.inner.as_mut() {
            Some(w) => w.flush().map_err(|source| self.error(source)),
            None => Ok(()),
        }
    }

    /// A [`WriteError`] for this file.
    pub fn error(&self, source: std::io::Error) -> WriteError {
        WriteError {
            file: self.file.clone(),
            source,
        }
    }

    /// Flushes and returns the underlying writer.
    pub fn into_inner(mut self) -> Result<W, WriteError> {
        self.flush()?;
        Ok(self.inner.take().expect("present until into_inner"))
    }
}

impl<W: Write> Drop for BufferedOut<W> {
    fn drop(&mut self) {
        let _ = self.flush();
    }
}
