//! Opening an NMEA input: a serial device (baud rate and raw mode set with termios), a FIFO,
//! standard input (`-`) or a regular file; waiting for input with `poll(2)`.

use std::fs::{File, OpenOptions};
use std::io;
use std::os::fd::{AsRawFd, FromRawFd};
use std::os::unix::fs::{FileTypeExt, OpenOptionsExt};
use std::path::Path;

/// What the input is.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum DeviceKind {
    /// A terminal (serial port, USB CDC-ACM, pseudo-terminal): baud rate and raw mode set.
    Serial,
    /// Another character device (no termios).
    CharDevice,
    /// A named pipe, opened read-write so that it never reports end of file between writers.
    Fifo,
    /// Standard input (`-`): end of file ends the source.
    Stdin,
    /// A regular file, read once to its end.
    File,
}

impl DeviceKind {
    /// True if end of file or a read error means the device went away and should be reopened
    /// (serial devices, which may be unplugged), rather than the end of the input.
    pub fn reopens(self) -> bool {
        matches!(self, Self::Serial | Self::CharDevice)
    }
}

/// The termios speed constant of `baud`, or `None` if it is not a standard rate.
pub fn speed_of(baud: u32) -> Option<libc::speed_t> {
    Some(match baud {
        1200 => libc::B1200,
        2400 => libc::B2400,
        4800 => libc::B4800,
        9600 => libc::B9600,
        19200 => libc::B19200,
        38400 => libc::B38400,
        57600 => libc::B57600,
        115200 => libc::B115200,
        230400 => libc::B230400,
        460800 => libc::B460800,
        921600 => libc::B921600,
        _ => return None,
    })
}

fn check(rc: libc::c_int) -> io::Result<()> {
    if rc == 0 {
        Ok(())
    } else {
        Err(io::Error::last_os_error())
    }
}

/// Puts the terminal `f` in raw mode (no echo, no line editing, 8 data bits, no parity, one
/// stop bit, no flow control, modem lines ignored) at `speed`, and discards pending input.
pub fn set_raw(f: &File, speed: libc::speed_t) -> io::Result<()> {
    let fd = f.as_raw_fd();
    // SAFETY: termios is plain data; tcgetattr fills it for a valid fd.
    let mut t: libc::termios = unsafe { std::mem::zeroed() };
    // SAFETY: `fd` is open for the lifetime of `f`; `t` is a valid, writable termios.
    check(unsafe { libc::tcgetattr(fd, &mut t) })?;
    // SAFETY: `t` is a valid termios.
    unsafe { libc::cfmakeraw(&mut t) };
    t.c_cflag |= libc::CLOCAL | libc::CREAD;
    t.c_cflag &= !(libc::CSTOPB | libc::CRTSCTS);
    t.c_iflag &= !(libc::IXON | libc::IXOFF | libc::IXANY);
    t.c_cc[libc::VMIN] = 1;
    t.c_cc[libc::VTIME] = 0;
    // SAFETY: `t` is a valid termios and `speed` a termios speed constant.
    check(unsafe { libc::cfsetispeed(&mut t, speed) })?;
    // SAFETY: as above.
    check(unsafe { libc::cfsetospeed(&mut t, speed) })?;
    // SAFETY: `fd` is open; `t` is a valid termios.
    check(unsafe { libc::tcsetattr(fd, libc::TCSANOW, &t) })?;
    // SAFETY: `fd` is open.
    check(unsafe { libc::tcflush(fd, libc::TCIFLUSH) })?;
    Ok(())
}

/// Opens `path` (`-` for standard input) for reading NMEA at `speed`.
pub fn open(path: &Path, speed: libc::speed_t) -> io::Result<(File, DeviceKind)> {
    if path.as_os_str() == "-" {
        // SAFETY: dup of fd 0 returns a new descriptor we own (or -1).
        let fd = unsafe { libc::dup(0) };
        if fd < 0 {
            return Err(io::Error::last_os_error());
        }
        // SAFETY: `fd` is a freshly duplicated descriptor owned by nobody else.
        return Ok((unsafe { File::from_raw_fd(fd) }, DeviceKind::Stdin));
    }
    let ft = std::fs::metadata(path)?.file_type();
    if ft.is_fifo() {
        // Read-write: we are a writer ourselves, so the pipe never reports end of file when
        // the producer closes it, and a restarted producer is read on.
        let f = OpenOptions::new()
            .read(true)
            .write(true)
            .custom_flags(libc::O_NONBLOCK)
            .open(path)?;
        return Ok((f, DeviceKind::Fifo));
    }
    if ft.is_char_device() {
        let f = OpenOptions::new()
            .read(true)
            .custom_flags(libc::O_NOCTTY | libc::O_NONBLOCK)
            .open(path)?;
        // SAFETY: isatty only inspects the descriptor.
        let tty = unsafe { libc::isatty(f.as_raw_fd()) } == 1;
        if tty {
            set_raw(&f, speed)?;
            return Ok((f, DeviceKind::Serial));
        }
        return Ok((f, DeviceKind::CharDevice));
    }
    Ok((File::open(path)?, DeviceKind::File))
}

/// What [`wait_readable`] saw.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Ready {
    /// Data (or end of file) can be read without blocking.
    Readable,
    /// Nothing within the timeout.
    Timeout,
    /// The other end hung up or the device failed, with nothing left to read.
    HangUp,
}

/// Waits up to `timeout_ms` for `f` to become readable.
pub fn wait_readable(f: &File, timeout_ms: i32) -> io::Result<Ready> {
    let mut p = libc::pollfd {
        fd: f.as_raw_fd(),
        events: libc::POLLIN,
        revents: 0,
    };
    // SAFETY: one valid pollfd.
    let rc = unsafe { libc::poll(&mut p, 1, timeout_ms) };
    if rc < 0 {
        let e = io::Error::last_os_error();
        return if e.kind() == io::ErrorKind::Interrupted {
            Ok(Ready::Timeout)
        } else {
            Err(e)
        };
    }
    if rc == 0 {
        return Ok(Ready::Timeout);
    }
    if p.revents & libc::POLLIN != 0 {
        Ok(Ready::Readable)
    } else if p.revents & (libc::POLLHUP | libc::POLLERR | libc::POLLNVAL) != 0 {
        Ok(Ready::HangUp)
    } else {
        Ok(Ready::Timeout)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn standard_rates_only() {
        assert_eq!(speed_of(9600), Some(libc::B9600));
        assert_eq!(speed_of(115200), Some(libc::B115200));
        assert_eq!(speed_of(9601), None);
    }

    #[test]
    fn kinds_of_inputs() {
        let dir = tempfile::tempdir().unwrap();
        let file = dir.path().join("log.nmea");
        std::fs::write(&file, b"").unwrap();
        assert_eq!(open(&file, libc::B9600).unwrap().1, DeviceKind::File);
        let fifo = dir.path().join("fifo");
        let c = std::ffi::CString::new(fifo.as_os_str().as_encoded_bytes()).unwrap();
        // SAFETY: a valid NUL-terminated path.
        assert_eq!(unsafe { libc::mkfifo(c.as_ptr(), 0o600) }, 0);
        let (f, kind) = open(&fifo, libc::B9600).unwrap();
        assert_eq!(kind, DeviceKind::Fifo);
        // Nobody writes: poll times out rather than reporting end of file.
        assert_eq!(wait_readable(&f, 10).unwrap(), Ready::Timeout);
        let (_, kind) = open(Path::new("/dev/null"), libc::B9600).unwrap();
        assert_eq!(kind, DeviceKind::CharDevice);
        assert!(open(&dir.path().join("missing"), libc::B9600).is_err());
    }
}
