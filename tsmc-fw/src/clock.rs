//! A free-running 32-bit tick counter from the core's 24-bit SysTick: the SysTick
//! exception counts the wraps, so the counter stays right however long the main loop
//! waits (a read-twice check handles a wrap between the two reads).
//!
//! Under `qemu-system-arm -icount shift=0` one instruction is one nanosecond of virtual
//! time, so a tick is `1000 / TICKS_PER_US` instructions: 40 on mps2-an386 (25 MHz),
//! 1000/168 ≈ 5.95 on the STM32F405 model (168 MHz). The SysTick exception adds its few
//! instructions to whatever it interrupts once every 2²⁴ ticks (0.67 s on mps2, 0.1 s on
//! the F405).

use core::sync::atomic::{AtomicU32, Ordering};

use cortex_m::peripheral::syst::SystClkSource;
use cortex_m::peripheral::SYST;
use cortex_m_rt::exception;

/// SysTick counts down from this (24 bits).
const RELOAD: u32 = 0x00FF_FFFF;

static WRAPS: AtomicU32 = AtomicU32::new(0);

#[exception]
fn SysTick() {
    WRAPS.fetch_add(1, Ordering::Relaxed);
}

/// Starts SysTick on the core clock, with its wrap exception.
pub fn start(syst: &mut SYST) {
    syst.set_clock_source(SystClkSource::Core);
    syst.set_reload(RELOAD);
    syst.clear_current();
    syst.enable_interrupt();
    syst.enable_counter();
}

/// Ticks since [`start`], wrapping at 2³².
pub fn now() -> u32 {
    loop {
        let wraps = WRAPS.load(Ordering::Relaxed);
        let down = SYST::get_current();
        if WRAPS.load(Ordering::Relaxed) == wraps {
            return (wraps << 24) | (RELOAD - down);
        }
    }
}

/// The raw SysTick count (24 bits, counting down), for timing inside an interrupt
/// handler, where the wrap exception may be pending and [`now`] could miss a wrap (used
/// by the boards that receive by interrupt).
#[cfg_attr(not(feature = "f405"), allow(dead_code))]
pub fn raw() -> u32 {
    SYST::get_current()
}

/// Ticks from a [`raw`] reading to now, for intervals shorter than 2²⁴ ticks.
#[cfg_attr(not(feature = "f405"), allow(dead_code))]
pub fn raw_since(start: u32) -> u32 {
    start.wrapping_sub(SYST::get_current()) & RELOAD
}
