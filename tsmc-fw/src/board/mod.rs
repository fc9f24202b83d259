//! The boards: what the node needs from the hardware, and the two that implement it.
//!
//! A board is a byte pipe to the host (a UART), a free-running tick counter (SysTick,
//! extended to 32 bits by [`crate::clock`]), and a safe state for the outputs. Everything
//! else — framing, handshake, watchdog, the control law — is `tsmc-proto`'s node, the
//! same code the host's emulation runs. One board is compiled in, chosen by a cargo
//! feature: `mps2` (the default; QEMU's `mps2-an386`), `f405` (STM32F405, the MCU of
//! ODrive v3; QEMU's `netduinoplus2` with the `qemu` feature) or `g431` (STM32G431 of
//! the B-G431B-ESC1; built, not run: QEMU has no model of it).

/// What the control loop needs from a board.
pub trait Board {
    /// SysTick ticks a microsecond (the core clock in MHz).
    const TICKS_PER_US: u32;
    /// A received byte, if one is waiting (never blocks).
    fn try_read(&mut self) -> Option<u8>;
    /// Whether a whole frame (its `0x00` delimiter) has arrived and not yet been read:
    /// a board that receives by interrupt counts delimiters, so that the loop takes
    /// bytes once a frame, not once a byte; a polled board cannot know, and says `true`.
    fn frame_waiting(&self) -> bool {
        true
    }
    /// Sends a byte, waiting while the transmitter is busy.
    fn write(&mut self, byte: u8);
    /// Whether the board runs the time-triggered loop ([`crate::control`]): its
    /// [`Board::send`] never waits for the line. A board without it withdraws the
    /// `Hello`'s sampled option, so a host asking for it is refused with the reason.
    const TIMED: bool = false;
    /// Hands the start of `bytes` to the transmitter without waiting for the line and
    /// returns how many bytes it took (the rest is offered again at the next pass). The
    /// default writes them all, waiting: right for a board that is not [`Board::TIMED`].
    fn send(&mut self, bytes: &[u8]) -> usize {
        for &b in bytes {
            self.write(b);
        }
        bytes.len()
    }
    /// SysTick ticks the receive interrupt has spent since the last call (0 for a
    /// polled receiver): counted into the period's receive part.
    fn take_rx_ticks(&mut self) -> u32 {
        0
    }
    /// Puts the outputs in their safe state (a drive would disable its PWM stage here;
    /// these boards have no power stage, so the safe state is the zero-torque command
    /// the node sends and the host holds).
    fn safe_state(&mut self);
}

/// The safe state from a panic, where the board value is out of reach: the same
/// transmitter, reached by its registers.
pub trait PanicPipe {
    /// Sends `bytes`, blocking.
    fn panic_write(bytes: &[u8]);
}

#[cfg(any(
    all(feature = "mps2", feature = "f405"),
    all(feature = "mps2", feature = "g431"),
    all(feature = "f405", feature = "g431")
))]
compile_error!("choose one board: `--features mps2` (the default), or `--no-default-features --features f405` (or `g431`)");
#[cfg(not(any(feature = "mps2", feature = "f405", feature = "g431")))]
compile_error!("no board chosen: build with the default `mps2` feature, or `--no-default-features --features f405` (or `g431`)");

#[cfg(any(feature = "mps2", feature = "f405"))]
mod rx;

#[cfg(feature = "mps2")]
pub mod mps2;
#[cfg(feature = "mps2")]
pub use mps2::Mps2 as Active;

#[cfg(feature = "f405")]
pub mod f405;
#[cfg(feature = "f405")]
pub use f405::F405 as Active;

#[cfg(feature = "g431")]
pub mod g431;
#[cfg(feature = "g431")]
pub use g431::G431 as Active;
