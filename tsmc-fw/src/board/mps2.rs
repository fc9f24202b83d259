//! QEMU's `mps2-an386` (Cortex-M4F, 25 MHz): the CMSDK APB UART0. Received bytes are
//! taken by its receive interrupt (IRQ 0; QEMU's machine wires UART0's RX to 0, TX to 1)
//! into the shared ring ([`super::rx`]), so the time-triggered loop finds whole frames
//! waiting; transmit is polled, and non-blocking for the time-triggered loop (what the
//! transmitter takes now; QEMU's UART sends every byte at once). This machine has no
//! device crate, so the interrupt is served by cortex-m-rt's `DefaultHandler`, which
//! gets the interrupt number.

use core::ptr::{read_volatile, write_volatile};

use cortex_m::interrupt::InterruptNumber;

use super::rx::{Filler, Rx};
use super::{Board, PanicPipe};

const DATA: usize = 0x00;
const STATE: usize = 0x04;
const CTRL: usize = 0x08;
const BAUDDIV: usize = 0x10;
const TX_FULL: u32 = 1 << 0;
const RX_FULL: u32 = 1 << 1;
const INTSTATUS: usize = 0x0C;
const TX_ENABLE: u32 = 1 << 0;
const RX_ENABLE: u32 = 1 << 1;
const RX_INTERRUPT: u32 = 1 << 3;

/// UART0's receive interrupt on mps2-an386.
#[derive(Clone, Copy)]
struct Uart0Rx;

// SAFETY: 0 is UART0 RX's interrupt number on this machine, a valid one.
unsafe impl InterruptNumber for Uart0Rx {
    fn number(self) -> u16 {
        0
    }
}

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
    rx: Rx,
}

impl Mps2 {
    /// Enables UART0's transmitter and receiver. The one dummy read of `DATA` after
    /// enabling the receiver avoids a stall of about a second before the first frame
    /// under QEMU.
    /// `None` only if the receive ring was already split (it cannot be, at reset).
    pub fn init(_core: &mut cortex_m::Peripherals) -> Option<Self> {
        let uart = Uart { base: UART0 };
        uart.write_reg(BAUDDIV, 16); // the smallest divider; QEMU's wire has no baud
                                     // TX must be enabled or TX_FULL sticks
        uart.write_reg(CTRL, TX_ENABLE | RX_ENABLE | RX_INTERRUPT);
        let _ = uart.read_reg(DATA);
        let rx = Rx::split()?;
        // SAFETY: the handler below is ready and the ring split.
        unsafe { cortex_m::peripheral::NVIC::unmask(Uart0Rx) };
        Some(Mps2 { uart, rx })
    }
}

impl Board for Mps2 {
    const TICKS_PER_US: u32 = 25;

    fn try_read(&mut self) -> Option<u8> {
        self.rx.try_read()
    }

    fn frame_waiting(&self) -> bool {
        self.rx.frame_waiting()
    }

    fn take_rx_ticks(&mut self) -> u32 {
        self.rx.take_ticks()
    }

    fn write(&mut self, byte: u8) {
        self.uart.write(byte);
    }

    const TIMED: bool = true;

    /// As many bytes as the transmitter takes now, without waiting (QEMU's UART sends
    /// each at once, so all of them there).
    fn send(&mut self, bytes: &[u8]) -> usize {
        let mut n = 0;
        for &b in bytes {
            if self.uart.read_reg(STATE) & TX_FULL != 0 {
                break;
            }
            self.uart.write_reg(DATA, u32::from(b));
            n += 1;
        }
        n
    }

    fn safe_state(&mut self) {}
}

// Every interrupt of this machine without a device crate (cortex-m-rt's
// `DefaultHandler`: its vector table's every interrupt entry): the trampoline that times
// it, around its work below.
super::rx::timed_handler!(DefaultHandler, uart0_rx);

/// The interrupt work: UART0's receive (interrupt 0, the one enabled) drained into the
/// ring; any other interrupt returns at once. Called only from the trampoline.
extern "C" fn uart0_rx() {
    // the handler's own end of the ring, touched by this function only (and it by the
    // interrupt only, which does not preempt itself)
    static mut FILLER: Filler = Filler::new();
    // the active exception (IPSR): interrupt 0 is exception 16
    let ipsr: u32;
    // SAFETY: reads a special register, touching no memory
    unsafe {
        core::arch::asm!("mrs {}, IPSR", out(reg) ipsr, options(nomem, nostack, preserves_flags))
    };
    if ipsr != 16 {
        return;
    }
    // SAFETY: as said above: one context, never reentered
    let filler = unsafe { &mut *core::ptr::addr_of_mut!(FILLER) };
    let uart = Uart { base: UART0 };
    // clear the interrupt first, then drain: a byte that lands after the drain raises
    // it again (cleared after the drain, it would sit in the one-byte buffer with no
    // interrupt, and QEMU would deliver nothing more)
    uart.write_reg(INTSTATUS, RX_INTERRUPT >> 2); // the RX interrupt is bit 1
    while uart.read_reg(STATE) & RX_FULL != 0 {
        filler.put(uart.read_reg(DATA) as u8);
    }
}

impl PanicPipe for Mps2 {
    fn panic_write(bytes: &[u8]) {
        let uart = Uart { base: UART0 };
        for &b in bytes {
            uart.write(b);
        }
    }
}
