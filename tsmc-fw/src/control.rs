//! The control loop, in the two ways the host's `Hello` can ask for.
//!
//! - **Event-triggered** (the default; what lock-step processor in the loop needs): the
//!   main loop takes bytes as they arrive, the node steps each measurement at once and
//!   the reply goes out before the next pass; the node's watchdog ticks once a period of
//!   SysTick time.
//! - **Time-triggered** (the `Hello`'s sampled option, for a free-running board): as a
//!   motor controller runs its control interrupt. SysTick wraps once a control period
//!   ([`clock::set_period`]) and pends PendSV, the lowest priority, where one pass runs:
//!   every byte received since the last pass (by interrupt into a ring on the F405) is
//!   handed to the node, which keeps the newest measurement; the node's tick steps it and
//!   advances the watchdog; the replies go to the transmitter without waiting for the
//!   line ([`Board::send`]). The main loop sleeps meanwhile. A period whose work is
//!   longer than the period is an overrun (the next PendSV is already pending when the
//!   pass ends, and a period is skipped), counted in Telemetry.
//!
//! The loop's state moves between the two contexts whole: the main loop hands it to
//! PendSV when a time-triggered `Hello` is accepted, PendSV hands it back when an
//! event-triggered one is, so neither ever touches it while the other may.

use core::cell::Cell;

use cortex_m::interrupt::Mutex;
use cortex_m_rt::exception;
use tsmc_proto::Outbox;

use crate::board::{Active, Board};
use crate::{clock, log, stack, FwNode};

/// What the control loop owns.
pub struct Station {
    board: Active,
    node: &'static mut FwNode,
    out: &'static mut Outbox,
    /// Bytes of a frame not yet complete, across passes: the node is handed a frame
    /// once it is complete (or the buffer full), not a call a byte.
    rx: [u8; 64],
    held: usize,
    /// Event-triggered: when the watchdog ticks next (SysTick time).
    next_tick: Option<u32>,
    /// Receive work not yet counted in a period (ticks).
    rx_extra: u32,
    /// The handshake's period and the latched fault, as last logged (only a build that
    /// logs keeps it: without `defmt` the comparison would be code for nothing).
    #[cfg(feature = "defmt")]
    was: (Option<u32>, Option<tsmc_proto::FaultCode>),
}

/// The state on its way to PendSV (a reference: `None` is all zeros, so the cells are
/// .bss, not an initialised image in flash).
static TO_CONTROL: Mutex<Cell<Option<&'static mut Station>>> = Mutex::new(Cell::new(None));
/// The state on its way back to the main loop.
static TO_MAIN: Mutex<Cell<Option<&'static mut Station>>> = Mutex::new(Cell::new(None));

impl Station {
    /// The loop's state for `board` and `node`, nothing received yet.
    pub fn new(board: Active, node: &'static mut FwNode, out: &'static mut Outbox) -> Self {
        Station {
            board,
            node,
            out,
            rx: [0; 64],
            held: 0,
            next_tick: None,
            rx_extra: 0,
            #[cfg(feature = "defmt")]
            was: (None, None),
        }
    }

    /// The control period in SysTick ticks (`u32::MAX` before a handshake).
    #[inline(never)] // one copy for both loops (flash)
    fn period_ticks(&self) -> u32 {
        self.node.period_us().map_or(u32::MAX, |us| {
            us.saturating_mul(<Active as Board>::TICKS_PER_US)
        })
    }

    /// Hands `rx[..held]` to the node.
    fn hand_over(&mut self) {
        if let Some(bytes) = self.rx.get(..self.held) {
            self.node.receive_timed(bytes, self.out, clock::now);
        }
        self.held = 0;
    }

    /// Offers the outbox to the transmitter; what it did not take stays for the next
    /// pass (`wait`: byte by byte, waiting on the line, as the event-triggered loop
    /// always has: cheaper than the ring when nothing else is due).
    fn flush(&mut self, wait: bool) {
        if wait {
            for &b in self.out.iter() {
                self.board.write(b);
            }
            self.out.clear();
            return;
        }
        let n = self.board.send(self.out);
        if n >= self.out.len() {
            self.out.clear();
            return;
        }
        // what was not taken moves to the front (checked indexing: no panic path)
        let rest = self.out.len() - n;
        for i in 0..rest {
            if let Some(&b) = self.out.get(i + n) {
                if let Some(d) = self.out.get_mut(i) {
                    *d = b;
                }
            }
        }
        self.out.truncate(rest);
    }

    /// After a pass: the log on a change, the stack's last high-water mark for the
    /// next Telemetry (the scan itself runs in spare time: [`stack::now_and_then`]).
    fn housekeeping(&mut self) {
        #[cfg(feature = "defmt")]
        {
            let now_state = (self.node.period_us(), self.node.fault());
            if now_state != self.was {
                log::state(now_state.0, now_state.1);
                self.was = now_state;
            }
        }
        self.node.set_stack_bytes(stack::last());
    }

    /// One pass of the loop: from the main loop event-triggered (`timed` false), once a
    /// period from PendSV time-triggered. One function for both, for flash. Returns
    /// whether it handed a frame to the node (event-triggered: whether it was busy).
    ///
    /// The period's parts count each instruction once: the pass's window runs from its
    /// first clock read to its last (the housekeeping inside it); an interrupt that lands
    /// inside a window that counts is in it by the clock, so its own count
    /// ([`Board::take_rx_ticks`], taken at the start and at the end of the pass) is
    /// added only for the time outside such windows.
    #[inline(never)]
    fn pass(&mut self, timed: bool) -> bool {
        let started = clock::now();
        self.rx_extra = self.rx_extra.wrapping_add(self.board.take_rx_ticks());
        let mut took = false;
        let mut complete = false;
        // event-triggered: the bytes of one frame, answered before reading on;
        // time-triggered: every byte that has arrived (the node keeps the newest
        // measurement for the tick)
        while self.held < self.rx.len() && (timed || self.board.frame_waiting()) {
            let Some(b) = self.board.try_read() else {
                break;
            };
            if let Some(slot) = self.rx.get_mut(self.held) {
                *slot = b;
            }
            self.held += 1;
            took = true;
            if b == 0 || self.held == self.rx.len() {
                // a frame longer than the buffer goes over in pieces, in this pass: only
                // its delimiter ends it (a piece that ended the pass was counted as a
                // frame of its own, belonging to no period: 3,600 instructions of the
                // Panda's 70-byte measurement left out of its period)
                self.hand_over();
                if b == 0 {
                    complete = true;
                    if !timed {
                        break;
                    }
                }
            }
        }
        let period = self.period_ticks();
        if timed {
            // the control tick: the step, then the watchdog
            self.node.tick_timed(self.out, clock::now);
        } else if self.node.period_us().is_some() {
            // the watchdog: one tick a control period of SysTick time
            let now = clock::now();
            let due = *self.next_tick.get_or_insert(now.wrapping_add(period));
            if now.wrapping_sub(due) < u32::MAX / 2 {
                self.node.tick_timed(self.out, clock::now);
                self.next_tick = Some(due.wrapping_add(period));
            }
        }
        if self.node.faulted() {
            self.board.safe_state();
        }
        self.flush(!timed);
        self.housekeeping();
        // The period's parts, if this pass stepped a measurement (the node knows). The
        // receive part also counts the passes that only took bytes of it from the
        // receiver, and the receive interrupt's time before them.
        let ended = clock::now();
        let inside = self.board.take_rx_ticks();
        if self.node.end_period(started, ended, self.rx_extra, period) || (complete && !timed) {
            // a period ended, or (event-triggered) a frame that was not a measurement
            // (a Hello, a heartbeat) did: that work belongs to no control period (the
            // interrupts inside the window are in it by the clock)
            self.rx_extra = 0;
        } else if took {
            // bytes of a frame taken: the window counts, the interrupts in it with it
            self.rx_extra = self.rx_extra.wrapping_add(ended.wrapping_sub(started));
        } else {
            // a pass that took nothing: its window is not counted, the interrupts that
            // landed in it are
            self.rx_extra = self.rx_extra.wrapping_add(inside);
        }
        complete
    }
}

/// The main loop: event-triggered passes, and while the host asks for a time-triggered
/// node, sleep while PendSV runs it.
pub fn run(mut st: &'static mut Station) -> ! {
    log::started();
    let mut idle = 0u32;
    loop {
        if !st.pass(false) {
            stack::now_and_then(&mut idle);
        }
        if st.node.sampled() {
            st = timed(st);
        }
    }
}

/// Hands `st` to PendSV with SysTick wrapping once a period, sleeps until PendSV hands
/// it back (an event-triggered Hello), and returns it.
fn timed(st: &'static mut Station) -> &'static mut Station {
    let period = st.period_ticks();
    cortex_m::interrupt::free(|cs| TO_CONTROL.borrow(cs).set(Some(st)));
    clock::set_period(Some(period));
    let mut wakes = 0u32;
    loop {
        cortex_m::asm::wfi();
        stack::now_and_then(&mut wakes);
        if let Some(st) = cortex_m::interrupt::free(|cs| TO_MAIN.borrow(cs).take()) {
            st.next_tick = None; // the watchdog's clock restarts with the main loop
            return st;
        }
    }
}

#[exception]
fn PendSV() {
    // the state, owned by this handler while the node is time-triggered
    static mut ST: Option<&'static mut Station> = None;
    static mut PERIOD: u32 = 0;
    if ST.is_none() {
        *ST = cortex_m::interrupt::free(|cs| TO_CONTROL.borrow(cs).take());
        if let Some(st) = ST.as_ref() {
            *PERIOD = st.period_ticks();
        }
    }
    let Some(st) = ST.as_mut() else {
        return;
    };
    st.pass(true);
    if !st.node.sampled() {
        // an event-triggered Hello (or none accepted): back to the main loop
        clock::set_period(None);
        let back = ST.take();
        cortex_m::interrupt::free(|cs| TO_MAIN.borrow(cs).set(back));
    } else if st.period_ticks() != *PERIOD {
        // a new time-triggered Hello with another period
        *PERIOD = st.period_ticks();
        clock::set_period(Some(*PERIOD));
    }
}
