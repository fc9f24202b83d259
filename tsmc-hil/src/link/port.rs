//! A byte stream whose reads can be bounded in time.
//!
//! Both ends of a wall-clock link wait on a deadline: the host for the period's end
//! ([`crate::link::realtime`]), the node server for its next tick
//! ([`crate::link::serial::serve`]). A read that blocks for a fixed poll interval
//! instead (a port opened with a 10 ms timeout) oversleeps each deadline by up to that
//! interval, and the periods then come in bursts of it. Every wait is therefore given
//! its own bound, the time left to the deadline, before it starts.

use std::io::{self, Read, Write};
use std::time::Duration;

/// The shortest bound a wait is given: a socket takes a zero timeout as "block for
/// ever" (and refuses it), so a wait whose deadline has passed polls for 1 µs.
pub const MIN_WAIT: Duration = Duration::from_micros(1);

/// A serial port, pty or socket whose next reads return after at most a given wait
/// (with the bytes that arrived, or `TimedOut`/`WouldBlock` if none did).
pub trait Port: Read + Write {
    /// Bounds the following reads to `wait` (raised to [`MIN_WAIT`]). A serial port
    /// bounds its writes by the same timeout: a writer sets its own first.
    fn wait_at_most(&mut self, wait: Duration) -> io::Result<()>;
}

impl Port for Box<dyn serialport::SerialPort> {
    fn wait_at_most(&mut self, wait: Duration) -> io::Result<()> {
        self.set_timeout(wait.max(MIN_WAIT))
            .map_err(io::Error::from)
    }
}

impl Port for serialport::TTYPort {
    fn wait_at_most(&mut self, wait: Duration) -> io::Result<()> {
        serialport::SerialPort::set_timeout(self, wait.max(MIN_WAIT)).map_err(io::Error::from)
    }
}

impl Port for std::net::TcpStream {
    fn wait_at_most(&mut self, wait: Duration) -> io::Result<()> {
        self.set_read_timeout(Some(wait.max(MIN_WAIT)))
    }
}

impl Port for std::os::unix::net::UnixStream {
    fn wait_at_most(&mut self, wait: Duration) -> io::Result<()> {
        self.set_read_timeout(Some(wait.max(MIN_WAIT)))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::time::Instant;

    /// A pty whose other end stays silent: a read bounded to 2 ms returns after about
    /// 2 ms, not after the 10 ms the port was opened with (the burst this module
    /// prevents). 5 ms of slack: a scheduler delay on a loaded machine, still half the
    /// fixed interval's overshoot.
    #[test]
    fn a_bounded_read_returns_at_its_bound() {
        let (_master, slave) = serialport::TTYPort::pair().expect("pty pair");
        let mut port = slave;
        serialport::SerialPort::set_timeout(&mut port, Duration::from_millis(10)).unwrap();
        port.wait_at_most(Duration::from_millis(2)).unwrap();
        let mut b = [0u8; 1];
        let t = Instant::now();
        let r = port.read(&mut b);
        let took = t.elapsed();
        assert!(matches!(
            r.map_err(|e| e.kind()),
            Err(io::ErrorKind::TimedOut | io::ErrorKind::WouldBlock)
        ));
        assert!(took >= Duration::from_millis(2), "{took:?}");
        assert!(took < Duration::from_millis(7), "{took:?}");
    }
}
