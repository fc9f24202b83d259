//! QEMU's `mps2-an386` (Cortex-M4F, 25 MHz): the CMSDK APB UART0, polled.

use core::ptr::{read_volatile, write_volatile};

use super::{Board, PanicPipe};

const DATA: usize = 0x00;
const STATE: usize = 0x04;
const CTRL: usize = 0x08;
const BAUDDIV: usize = 0x10;
const TX_FULL: u32 = 1 << 0;
const RX_FULL: u32 = 1 << 1;
const TX_ENABLE: u32 = 1 << 0;
const RX_ENABLE: u32 = 1 << 1;

/// UART0 of mps2-an386.
const UART0: usize = 0x4000_4000;

/// A CMSDK UART at a base address.
struct Uart {
    base: usize,
}

impl Uart {
    fn read_reg(&self, off: usize) -> u32 {
        // SAFETY: `base + off` is a register of the UART, a valid MMIO address on this
        // machine; volatile because the device changes it.
        unsafe { read_volatile((self.base + off) as *const u32) }
    }

    fn write_reg(&self, off: usize, v: u32) {
        // SAFETY: as in `read_reg`.
        unsafe { write_volatile((self.base + off) as *mut u32, v) }
    }

    fn write(&self, b: u8) {
        while self.read_reg(STATE) & TX_FULL != 0 {}
        self.write_reg(DATA, u32::from(b));
    }
}

/// The mps2-an386 board: UART0 to the host.
pub struct Mps2 {
    uart: Uart,
}

impl Mps2 {
    /// Enables UART0's transmitter and receiver. The one dummy read of `DATA` after
    /// enabling the receiver avoids a stall of about a second before the first frame
    /// under QEMU.
    pub fn init(_core: &mut cortex_m::Peripherals) -> Self {
        let uart = Uart { base: UART0 };
        uart.write_reg(BAUDDIV, 16); // the smallest divider; QEMU's wire has no baud
        uart.write_reg(CTRL, TX_ENABLE | RX_ENABLE); // TX must be enabled or TX_FULL sticks
        let _ = uart.read_reg(DATA);
        Mps2 { uart }
    }
}

impl Board for Mps2 {
    const TICKS_PER_US: u32 = 25;

    fn try_read(&mut self) -> Option<u8> {
        if self.uart.read_reg(STATE) & RX_FULL != 0 {
            Some(self.uart.read_reg(DATA) as u8)
        } else {
            None
        }
    }

    fn write(&mut self, byte: u8) {
        self.uart.write(byte);
    }

    fn safe_state(&mut self) {}
}

impl PanicPipe for Mps2 {
    fn panic_write(bytes: &[u8]) {
        let uart = Uart { base: UART0 };
        for &b in bytes {
            uart.write(b);
        }
    }
}
