//! The CMSDK APB UART of the mps2 boards: a byte pipe, polled.

use core::ptr::{read_volatile, write_volatile};

const DATA: usize = 0x00;
const STATE: usize = 0x04;
const CTRL: usize = 0x08;
const BAUDDIV: usize = 0x10;
const TX_FULL: u32 = 1 << 0;
const RX_FULL: u32 = 1 << 1;
const TX_ENABLE: u32 = 1 << 0;
const RX_ENABLE: u32 = 1 << 1;

/// UART0 of mps2-an386.
pub const UART0: usize = 0x4000_4000;

/// A CMSDK UART at a base address.
pub struct Uart {
    base: usize,
}

impl Uart {
    /// Enables transmit and receive. The one dummy read of `DATA` after enabling the
    /// receiver avoids a stall of about a second before the first frame under QEMU.
    pub fn new(base: usize) -> Self {
        let u = Uart { base };
        u.write_reg(BAUDDIV, 16); // the smallest divider; QEMU's wire has no baud
        u.write_reg(CTRL, TX_ENABLE | RX_ENABLE); // TX must be enabled or TX_FULL sticks
        let _ = u.read_reg(DATA);
        u
    }

    fn read_reg(&self, off: usize) -> u32 {
        // SAFETY: `base + off` is a register of the UART, a valid MMIO address on this
        // machine; volatile because the device changes it.
        unsafe { read_volatile((self.base + off) as *const u32) }
    }

    fn write_reg(&self, off: usize, v: u32) {
        // SAFETY: as in `read_reg`.
        unsafe { write_volatile((self.base + off) as *mut u32, v) }
    }

    /// A received byte, if one is waiting.
    pub fn try_read(&self) -> Option<u8> {
        if self.read_reg(STATE) & RX_FULL != 0 {
            Some(self.read_reg(DATA) as u8)
        } else {
            None
        }
    }

    /// Sends a byte, waiting while the transmit buffer is full.
    pub fn write(&self, b: u8) {
        while self.read_reg(STATE) & TX_FULL != 0 {}
        self.write_reg(DATA, u32::from(b));
    }
}
