//! A serial port as a [`Link`]: a device (USB-serial board, pseudo-terminal) opened by
//! path and held exclusively (serialport takes `flock(LOCK_EX | LOCK_NB)` on it, which
//! holds even against root), so that a second tiller on the same port is told it is busy.

use crate::{Link, LinkError};
use serialport::{SerialPort, TTYPort};

use std::io::{ErrorKind, Read, Write};
use std::time::Duration;

/// A serial port opened by path (8N1, no flow control).
#[derive(Debug)]
pub struct SerialLink {
    port: TTYPort,
    path: String,
}

impl SerialLink {
    /// Opens `path` at `baud`, exclusively. Errors name the path: `PATH: no
    /// such port`, `PATH: port busy`, or the system's reason.
    pub fn open(path: &str, baud: u32) -> Result<SerialLink, LinkError> {
        if baud == 0 {
            return Err(LinkError::Io(std::io::Error::new(
                ErrorKind::InvalidInput,
                format!("{path}: the baud rate must be a positive integer"),
            )));
        }
        if std::fs::metadata(path).is_err() {
            return Err(LinkError::NoPort(path.to_string()));
        }
        // serialport opens the tty exclusively: flock(LOCK_EX | LOCK_NB), which holds even
        // against root, and TIOCEXCL.
        let port = serialport::new(path, baud)
            .timeout(Duration::from_millis(100))
            .open_native()
            .map_err(|e| {
                if e.to_string().contains("lock") {
                    LinkError::Busy(path.to_string())
                } else {
                    LinkError::Io(std::io::Error::other(format!(
                        "{path}: cannot open the port: {e}"
                    )))
                }
            })?;
        Ok(SerialLink {
            port,
            path: path.to_string(),
        })
    }

    /// An already open port (for example one end of [`TTYPort::pair`]), without a lock.
    pub fn from_port(port: TTYPort, name: &str) -> SerialLink {
        SerialLink {
            port,
            path: name.to_string(),
        }
    }

    /// The port's path.
    pub fn path(&self) -> &str {
        &self.path
    }
}

impl Link for SerialLink {
    fn send(&mut self, bytes: &[u8]) -> Result<(), LinkError> {
        self.port
            .write_all(bytes)
            .and_then(|()| self.port.flush())
            .map_err(|e| match e.kind() {
                ErrorKind::TimedOut => LinkError::Timeout(Duration::from_millis(100)),
                _ => LinkError::Closed(format!("{}: {e}", self.path)),
            })
    }

    fn recv(&mut self, buf: &mut [u8], timeout: Duration) -> Result<usize, LinkError> {
        // A zero timeout would make the read block: wait at least a millisecond.
        self.port
            .set_timeout(timeout.max(Duration::from_millis(1)))
            .map_err(|e| LinkError::Closed(format!("{}: {e}", self.path)))?;
        match self.port.read(buf) {
            Ok(0) => Err(LinkError::Closed(format!("{}: end of file", self.path))),
            Ok(n) => Ok(n),
            Err(e) if e.kind() == ErrorKind::TimedOut || e.kind() == ErrorKind::WouldBlock => {
                Err(LinkError::Timeout(timeout))
            }
            Err(e) if e.kind() == ErrorKind::Interrupted => Ok(0),
            // EIO on a hung-up terminal, and the rest: the device is gone.
            Err(e) => Err(LinkError::Closed(format!("{}: {e}", self.path))),
        }
    }
}
