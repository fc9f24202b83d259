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
/// SysTick ticks spent in the receive interrupt, taken by [`Rx::take_ticks`].
static RX_TICKS: AtomicU32 = AtomicU32::new(0);

/// The loop's end of the ring.
pub struct Rx {
    ring: Consumer<'static, u8, RX_RING>,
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
        Some(Rx { ring: consumer })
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

    /// The interrupt's ticks since the last call.
    pub fn take_ticks(&mut self) -> u32 {
        RX_TICKS.swap(0, Ordering::Relaxed)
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

    /// Counts `ticks` of interrupt time into the period's receive part.
    pub fn spent(&mut self, ticks: u32) {
        RX_TICKS.fetch_add(ticks, Ordering::Relaxed);
    }
}
