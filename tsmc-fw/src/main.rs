//! # tsmc-fw
//!
//! The controller node of `tsmc-proto` as firmware for QEMU's `mps2-an386` (Cortex-M4F):
//! UART0 is the byte pipe, SysTick the clock, `tsmc-core` runs in f32 on the FPU. The
//! firmware adds only those two and the panic handler; everything else is the node code
//! the host's emulation runs too.
//!
//! Time per step is measured with SysTick around each controller step and reported in
//! every Telemetry frame (`step_ticks`). Under `qemu-system-arm -icount shift=0` one
//! instruction is one nanosecond of virtual time and SysTick counts at the board's
//! 25 MHz, so one tick is 40 instructions.
//!
//! The reference trajectory is the paper's Section 4, compiled in.
#![no_std]
#![no_main]
#![deny(unsafe_op_in_unsafe_fn)]

mod uart;

use cortex_m::peripheral::syst::SystClkSource;
use cortex_m_rt::entry;
use tsmc_core::{SumOfSines, TwoLinkParams};

/// The controller's arm model: the two-link model (28) of Section 4, seven parameters;
/// with the `planar` feature the generic planar model of the same arm, six (for
/// comparing the two on the target: `cargo build --release --features planar`).
#[cfg(not(feature = "planar"))]
type Model = tsmc_core::TwoLink<f32>;
#[cfg(not(feature = "planar"))]
const Q: usize = 7;
#[cfg(feature = "planar")]
type Model = tsmc_core::Planar<f32, 2>;
#[cfg(feature = "planar")]
const Q: usize = 6;

#[cfg(not(feature = "planar"))]
fn model() -> Model {
    TwoLinkParams::<f32>::section4().model()
}
#[cfg(feature = "planar")]
fn model() -> Model {
    tsmc_core::PlanarParams::from_two_link(&TwoLinkParams::<f32>::section4()).model()
}
use tsmc_proto::{encode, status, Command, Message, Node, Outbox, MAX_FRAME};

use uart::{Uart, UART0};

/// How far below the top of the stack the paint reaches (bytes).
const STACK_WINDOW: usize = 32 * 1024;
/// The paint.
const PAINT: u32 = 0xA5A5_A5A5;

extern "C" {
    /// The top of the stack (cortex-m-rt's linker script).
    static _stack_start: u32;
}

fn stack_top() -> usize {
    // only the address of the linker symbol is taken, never its value
    core::ptr::addr_of!(_stack_start) as usize
}

/// Paints the unused stack below the current stack pointer, down to `STACK_WINDOW`
/// below its top.
fn paint_stack() {
    let sp = cortex_m::register::msp::read() as usize;
    let bottom = stack_top() - STACK_WINDOW;
    let mut a = bottom;
    while a + 64 < sp {
        // SAFETY: [bottom, sp − 64) is RAM below the live stack frame, unused by
        // anything else (no heap, statics live at the start of RAM).
        unsafe { core::ptr::write_volatile(a as *mut u32, PAINT) };
        a += 4;
    }
}

/// The stack's high-water mark: bytes from the top down to the lowest word the paint
/// no longer holds (capped at the window).
fn stack_used() -> u32 {
    let bottom = stack_top() - STACK_WINDOW;
    let mut a = bottom;
    // SAFETY: reads of painted RAM, as in `paint_stack`.
    while a < stack_top() && unsafe { core::ptr::read_volatile(a as *const u32) } == PAINT {
        a += 4;
    }
    (stack_top() - a) as u32
}

/// SysTick counts down from this (24 bits).
const RELOAD: u32 = 0x00FF_FFFF;
/// SysTick ticks a microsecond (the board's 25 MHz system clock).
const TICKS_PER_US: u32 = 25;

/// A free-running 32-bit tick counter made from the 24-bit SysTick, valid as long as it
/// is read at least once every 2²⁴ ticks (0.67 s): the main loop reads it every pass.
struct Clock {
    last: u32,
    total: u32,
}

impl Clock {
    fn now(&mut self) -> u32 {
        let v = RELOAD - cortex_m::peripheral::SYST::get_current();
        let d = v.wrapping_sub(self.last) & RELOAD;
        self.last = v;
        self.total = self.total.wrapping_add(d);
        self.total
    }
}

#[entry]
fn main() -> ! {
    let Some(mut p) = cortex_m::Peripherals::take() else {
        // taken once, at reset: cannot fail; park safely if it ever did
        loop {
            cortex_m::asm::wfi();
        }
    };
    p.SYST.set_clock_source(SystClkSource::Core);
    p.SYST.set_reload(RELOAD);
    p.SYST.clear_current();
    p.SYST.enable_counter();

    paint_stack();
    let uart = Uart::new(UART0);
    let mut frames: u32 = 0;
    let mut clock = Clock { last: 0, total: 0 };
    let mut node: Node<f32, Model, SumOfSines<f64, 2, 2>, 2, Q> =
        Node::new(model(), SumOfSines::section4());
    let mut out = Outbox::new();
    let mut rx = [0u8; 64];
    let mut next_tick: Option<u32> = None;
    loop {
        let mut n = 0;
        for slot in rx.iter_mut() {
            match uart.try_read() {
                Some(b) => {
                    *slot = b;
                    n += 1;
                    if b == 0 {
                        break; // a frame is complete: answer it before reading on
                    }
                }
                None => break,
            }
        }
        if let Some(bytes) = rx.get(..n) {
            if !bytes.is_empty() {
                let mut c = || clock.now();
                node.receive_timed(bytes, &mut out, &mut c);
                // the scan walks up to 8 K words: once in 1024 passes, and at the start
                if frames % 1024 == 1 {
                    node.set_stack_bytes(stack_used());
                }
                frames = frames.wrapping_add(1);
            }
        }
        // the node's watchdog: one tick a control period of SysTick time
        if let Some(period_us) = node.period_us() {
            let period = period_us.saturating_mul(TICKS_PER_US);
            let now = clock.now();
            let due = *next_tick.get_or_insert(now.wrapping_add(period));
            if now.wrapping_sub(due) < u32::MAX / 2 {
                node.tick(&mut out);
                next_tick = Some(due.wrapping_add(period));
            }
        }
        for &b in out.iter() {
            uart.write(b);
        }
        out.clear();
    }
}

/// On a panic the outputs go to the safe state: one zero-torque command with every
/// fault bit set, then the core parks (a real drive would also cut its PWM here). The
/// host's drive timeout holds zero torque from then on.
#[panic_handler]
fn panic(_: &core::panic::PanicInfo) -> ! {
    let uart = Uart::new(UART0);
    let mut buf = [0u8; MAX_FRAME];
    let safe = Message::<2, Q>::Command(Command {
        torque: [0.0; 2],
        status: status::WATCHDOG | status::REJECTED,
    });
    if let Ok(n) = encode(u32::MAX, &safe, &mut buf) {
        for &b in buf.iter().take(n) {
            uart.write(b);
        }
    }
    loop {
        cortex_m::asm::wfi();
    }
}
