//! The receive ring of the boards that receive by interrupt (mps2 and the F405): the
//! UART's receive interrupt puts each byte into a [`heapless::spsc::Queue`] and counts
//! the frame delimiters, so that none is lost while the control step runs and the loop
//! reads the ring once a whole frame is there, not once a byte.

use core::cell::Cell;
use core::ptr::addr_of_mut;
use core::sync::atomic::{AtomicU32, Ordering};

use cortex_m::interrupt::Mutex;
use heapless::spsc::{Consumer, Producer, Queue};

/// Room for two of the longest frames (1,023 bytes; 4,095 on a spatial build, whose
/// Hello of up to 84 parameters is 1.5 KB: a ring shorter than a frame never holds it
/// whole, and the loop reads only whole frames), far more than arrive in a period.
const RX_RING: usize = 2 * tsmc_proto::MAX_FRAME;

static mut RX_QUEUE: Queue<u8, RX_RING> = Queue::new();
/// The interrupt's end of the ring, handed over once at init; the interrupt moves it
/// into its own state on its first run ([`Filler::take`]).
static HANDOFF: Mutex<Cell<Option<Producer<'static, u8, RX_RING>>>> = Mutex::new(Cell::new(None));
/// Delimiters (`0x00`) received and not yet read: whole frames waiting in the ring.
static FRAMES_WAITING: AtomicU32 = AtomicU32::new(0);
/// The receive interrupt's time, in 1/256 SysTick ticks: between its two clock reads and
/// its unseen part ([`UNSEEN_X256`]) a run, written by its trampoline
/// ([`timed_handler!`]), taken by [`Rx::take_ticks`]. (A 32-bit count of 1/256 ticks
/// holds 2²⁴ ticks of interrupt time between two takes; the loop takes it every pass.)
pub(crate) static RX_TIME_X256: AtomicU32 = AtomicU32::new(0);

/// The trampoline's instructions outside its two clock reads (the path without a wrap):
/// the two before the first read and the ten after the second, and one of the two reads
/// (the clock's difference spans the instructions from one read up to the other, one of
/// them included). The independent count of every instruction (the QEMU plugin of
/// `scripts/period_count.py`) checks the sum.
const UNSEEN_INSTRUCTIONS: u32 = 13;

/// What a run of the receive interrupt costs outside the clock's view, in 1/256 SysTick
/// ticks. Under QEMU (`-icount shift=0`: an instruction a nanosecond; exception entry and
/// return take none) the trampoline's unseen instructions; on silicon, in core cycles,
/// also the exception entry (12 cycles) and return (10) of the Cortex-M4's technical
/// reference manual, and one cycle an unseen instruction (an estimate: loads take two).
pub(crate) const UNSEEN_X256: u32 = if cfg!(any(feature = "mps2", feature = "qemu")) {
    UNSEEN_INSTRUCTIONS * <super::Active as super::Board>::TICKS_PER_US * 256 / 1000
} else {
    (UNSEEN_INSTRUCTIONS + 12 + 10) * 256
};

/// Defines the interrupt handler `$name` (the vector table's symbol) as a trampoline
/// around `$body` (an `extern "C" fn()`): SysTick's count is read at the trampoline's
/// third instruction, before anything else, and again after `$body` returns; the ticks
/// between the two reads, and the unseen part, go into [`RX_TIME_X256`]. Written in
/// assembly so that the instructions outside the two reads are a known number
/// ([`UNSEEN_INSTRUCTIONS`]): a handler written in Rust has a prologue and an epilogue of
/// the compiler's choosing outside whatever it reads (24 of the F405's 61 instructions a
/// byte, measured), which no count of its own can see.
macro_rules! timed_handler {
    ($name:ident, $body:path) => {
        /// The interrupt's entry: a trampoline that times its body (see
        /// `board::rx::timed_handler!`).
        #[unsafe(naked)]
        #[no_mangle]
        pub unsafe extern "C" fn $name() {
            core::arch::naked_asm!(
                // SysTick's current value (SYST_CVR, 0xE000E018), counting down
                "movw r0, #0xe018",
                "movt r0, #0xe000",
                "ldr r1, [r0]",
                "push {{r1, lr}}",
                "bl {body}",
                "pop {{r1, r2}}",
                "movw r0, #0xe018",
                "movt r0, #0xe000",
                "ldr r0, [r0]",
                // the ticks between the reads: start - end, plus a reload if it wrapped
                "subs r0, r1, r0",
                "bpl 1f",
                "movw r3, :lower16:{reload}",
                "movt r3, :upper16:{reload}",
                "ldr r3, [r3]",
                "adds r0, r0, r3",
                "adds r0, #1",
                "1:",
                // time += 256 ticks + the unseen part: a plain read-modify-write (this
                // handler is its one writer, and the loop's `swap`, an exclusive pair,
                // fails and retries when an exception comes between its two halves)
                "movw r3, :lower16:{time}",
                "movt r3, :upper16:{time}",
                "ldr r1, [r3]",
                "add.w r1, r1, r0, lsl #8",
                "movw r0, #{unseen}",
                "add r1, r0",
                "str r1, [r3]",
                "bx r2",
                body = sym $body,
                reload = sym $crate::clock::RELOAD,
                time = sym $crate::board::rx::RX_TIME_X256,
                unseen = const $crate::board::rx::UNSEEN_X256,
            )
        }
    };
}
pub(crate) use timed_handler;

/// The loop's end of the ring.
pub struct Rx {
    ring: Consumer<'static, u8, RX_RING>,
    /// The unseen part's fraction of a tick not yet counted (1/256 ticks).
    carry: u32,
}

impl Rx {
    /// Splits the ring, once, before the receive interrupt is unmasked: the loop's end
    /// is returned, the interrupt's is handed over. `None` if called twice.
    pub fn split() -> Option<Rx> {
        static TAKEN: core::sync::atomic::AtomicBool = core::sync::atomic::AtomicBool::new(false);
        if TAKEN.swap(true, Ordering::Relaxed) {
            return None;
        }
        // SAFETY: the one place the ring is borrowed (guarded above), before its
        // interrupt runs; from then on the interrupt owns the producer and the loop the
        // consumer, which `spsc` makes safe to use concurrently.
        let queue: &'static mut Queue<u8, RX_RING> = unsafe { &mut *addr_of_mut!(RX_QUEUE) };
        let (producer, consumer) = queue.split();
        cortex_m::interrupt::free(|cs| HANDOFF.borrow(cs).set(Some(producer)));
        Some(Rx {
            ring: consumer,
            carry: 0,
        })
    }

    /// The next received byte, if any.
    pub fn try_read(&mut self) -> Option<u8> {
        let b = self.ring.dequeue();
        if b == Some(0) {
            FRAMES_WAITING.fetch_sub(1, Ordering::Relaxed);
        }
        b
    }

    /// Whether a whole frame is waiting.
    pub fn frame_waiting(&self) -> bool {
        FRAMES_WAITING.load(Ordering::Relaxed) > 0
    }

    /// The interrupt's ticks since the last call: between its clock reads, and its runs'
    /// unseen part ([`UNSEEN_X256`]); the fraction of a tick is carried to the next call.
    pub fn take_ticks(&mut self) -> u32 {
        let t = RX_TIME_X256
            .swap(0, Ordering::Relaxed)
            .wrapping_add(self.carry);
        self.carry = t & 0xFF;
        t >> 8
    }
}

/// The interrupt's end of the ring.
pub struct Filler {
    ring: Option<Producer<'static, u8, RX_RING>>,
}

impl Filler {
    /// An end not yet taken: the interrupt keeps one in a `static mut` of its own.
    pub const fn new() -> Filler {
        Filler { ring: None }
    }

    /// Takes the producer handed over by [`Rx::split`], on the interrupt's first run.
    fn take(&mut self) {
        if self.ring.is_none() {
            self.ring = cortex_m::interrupt::free(|cs| HANDOFF.borrow(cs).take());
        }
    }

    /// Puts `byte` into the ring. A byte with no room is dropped; its frame then fails
    /// its CRC and the node counts it (1,023 bytes of room are never used up by a host
    /// that sends a frame a period).
    pub fn put(&mut self, byte: u8) {
        self.take();
        if let Some(p) = self.ring.as_mut() {
            if p.enqueue(byte).is_ok() && byte == 0 {
                FRAMES_WAITING.fetch_add(1, Ordering::Relaxed);
            }
        }
    }
}
