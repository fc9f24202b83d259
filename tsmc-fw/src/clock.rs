//! A free-running 32-bit tick counter from the core's 24-bit SysTick, which is also the
//! control timer of the time-triggered loop.
//!
//! The SysTick exception counts the wraps, so the counter stays right however long the
//! main loop waits (a read-twice check handles a wrap between the two reads). Free
//! running, SysTick wraps every 2²⁴ ticks (0.67 s on mps2, 0.1 s on the F405); for the
//! time-triggered loop ([`set_period`]) it wraps once a control period and its
//! exception pends PendSV, where the control step runs
//! ([`crate::control`]): the hardware tick at a high priority keeps the count, the
//! control work at the lowest priority can overrun without the clock losing a wrap.
//!
//! Under `qemu-system-arm -icount shift=0` one instruction is one nanosecond of virtual
//! time, so a tick is `1000 / TICKS_PER_US` instructions: 40 on mps2-an386 (25 MHz),
//! 1000/168 ≈ 5.95 on the STM32F405 model (168 MHz).

use core::sync::atomic::{AtomicBool, AtomicU32, Ordering};

use cortex_m::peripheral::syst::SystClkSource;
use cortex_m::peripheral::{SCB, SYST};
use cortex_m_rt::exception;

/// SysTick's largest reload (24 bits): the free-running period.
pub const FREE: u32 = 0x00FF_FFFF;

/// Wraps since the epoch began.
static WRAPS: AtomicU32 = AtomicU32::new(0);
/// The counter's value when the epoch (the current reload) began.
static BASE: AtomicU32 = AtomicU32::new(0);
/// SysTick's reload value in this epoch: a wrap every `RELOAD + 1` ticks.
pub(crate) static RELOAD: AtomicU32 = AtomicU32::new(FREE);
/// Whether each wrap pends the control step (PendSV).
static CONTROL: AtomicBool = AtomicBool::new(false);

#[exception]
fn SysTick() {
    WRAPS.fetch_add(1, Ordering::Relaxed);
    if CONTROL.load(Ordering::Relaxed) {
        SCB::set_pendsv();
    }
}

/// Starts SysTick on the core clock, free running, with its wrap exception.
pub fn start(syst: &mut SYST) {
    syst.set_clock_source(SystClkSource::Core);
    syst.set_reload(FREE);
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
            let r = RELOAD.load(Ordering::Relaxed);
            return BASE
                .load(Ordering::Relaxed)
                .wrapping_add(wraps.wrapping_mul(r.wrapping_add(1)))
                .wrapping_add(r.wrapping_sub(down));
        }
    }
}

/// Makes SysTick wrap every `ticks` ticks (2 ..= 2²⁴) and pend the control step
/// (PendSV) at each wrap, or, with `None`, run free again without pending it. The
/// counter carries on from its value (a change loses the few ticks it takes). Called
/// from the one context that owns the control loop, never while another reads the
/// clock.
#[inline(never)] // two callers (flash)
pub fn set_period(ticks: Option<u32>) {
    let reload = ticks.map_or(FREE, |t| t.clamp(2, FREE + 1) - 1);
    cortex_m::interrupt::free(|_| {
        // the count now, with a wrap whose exception is pending (masked here) included
        let r = RELOAD.load(Ordering::Relaxed);
        let before = SCB::is_pendst_pending();
        let mut down = SYST::get_current();
        let pending = SCB::is_pendst_pending();
        if pending != before {
            down = SYST::get_current(); // it wrapped between: read after the wrap
        }
        let wraps = WRAPS
            .load(Ordering::Relaxed)
            .wrapping_add(u32::from(pending));
        let t = BASE
            .load(Ordering::Relaxed)
            .wrapping_add(wraps.wrapping_mul(r.wrapping_add(1)))
            .wrapping_add(r.wrapping_sub(down));
        // SAFETY: SysTick's registers, in a critical section; the only other user is
        // its own exception, which is masked here and whose pending wrap is cleared with
        // the epoch it belonged to.
        let syst = unsafe { &*SYST::PTR };
        // SAFETY: as above (RVR takes 24 bits; `reload` is within them)
        unsafe { syst.rvr.write(reload) };
        // SAFETY: any write clears the current value; the counter reloads on the next
        // tick
        unsafe { syst.cvr.write(0) };
        SCB::clear_pendst();
        // the one tick at zero after the clear would read as a whole period: wait it
        // out (a tick is a few instructions; bounded in case the counter is stopped)
        let mut spins = 0u32;
        while SYST::get_current() == 0 && spins < 1024 {
            spins += 1;
        }
        WRAPS.store(0, Ordering::Relaxed);
        RELOAD.store(reload, Ordering::Relaxed);
        BASE.store(t, Ordering::Relaxed);
        CONTROL.store(ticks.is_some(), Ordering::Relaxed);
    });
}
