//! The stack's high-water mark, by painting: the unused stack is filled with a pattern
//! at start-up, and the lowest word no longer holding it is as deep as the stack went.
//!
//! The scan walks up to 8 K words (tens of thousands of instructions), so it runs in
//! the main loop's spare time ([`now_and_then`]: an idle pass event-triggered, a wake
//! from sleep time-triggered), never in a control period; the periods' passes read its
//! last result ([`last`]).

use core::sync::atomic::{AtomicU32, Ordering};

/// How far below the top of the stack the paint reaches (bytes): 16 KiB, 32 KiB on a
/// spatial build (its budget is 16 KiB: a window no larger could only say "at least
/// the budget"). Both within the stack region of every board the builds run on (the F405
/// has 110 KB below its statics; the G431's 28 KB takes only the 16 KiB builds).
const WINDOW: usize = if cfg!(feature = "spatial") {
    32 * 1024
} else {
    16 * 1024
};
/// The paint.
const PAINT: u32 = 0xA5A5_A5A5;

extern "C" {
    /// The top of the stack (cortex-m-rt's linker script).
    static _stack_start: u32;
}

fn top() -> usize {
    // only the address of the linker symbol is taken, never its value
    core::ptr::addr_of!(_stack_start) as usize
}

/// Paints the unused stack below the current stack pointer, down to `WINDOW` below its
/// top.
pub fn paint() {
    let sp = cortex_m::register::msp::read() as usize;
    let bottom = top() - WINDOW;
    let mut a = bottom;
    while a + 64 < sp {
        // SAFETY: [bottom, sp − 64) is RAM below the live stack frame, unused by
        // anything else (no heap; statics live at the start of RAM, far below on every
        // board: the window is smaller than each board's RAM minus its statics).
        unsafe { core::ptr::write_volatile(a as *mut u32, PAINT) };
        a += 4;
    }
}

/// The last scan's high-water mark (0 before the first).
static LAST: AtomicU32 = AtomicU32::new(0);

/// Scans once in 4,096 calls (the first call included), from the main loop's spare
/// time; `calls` is the caller's count.
#[inline(never)] // two callers (flash)
pub fn now_and_then(calls: &mut u32) {
    if calls.is_multiple_of(4096) {
        LAST.store(used(), Ordering::Relaxed);
    }
    *calls = calls.wrapping_add(1);
}

/// The last scan's high-water mark (bytes; 0 before the first scan).
pub fn last() -> u32 {
    LAST.load(Ordering::Relaxed)
}

/// The high-water mark: bytes from the top down to the lowest word the paint no longer
/// holds (capped at the window).
fn used() -> u32 {
    let bottom = top() - WINDOW;
    let mut a = bottom;
    // SAFETY: reads of painted RAM, as in `paint`.
    while a < top() && unsafe { core::ptr::read_volatile(a as *const u32) } == PAINT {
        a += 4;
    }
    (top() - a) as u32
}
