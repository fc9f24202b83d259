//! # tsmc-fw
//!
//! The controller node of `tsmc-proto` as Cortex-M4F firmware, on one of two boards
//! ([`board`]): QEMU's `mps2-an386` (feature `mps2`, the default) or the STM32F405 of
//! ODrive v3 (feature `f405`; under QEMU's `netduinoplus2` with the `qemu` feature).
//! The board gives a byte pipe and a clock; everything else is the node code the host's
//! emulation runs too, with `tsmc-core` in f32 on the FPU.
//!
//! Time per step is measured with SysTick around each controller step and reported in
//! every Telemetry frame (`step_ticks`); see [`clock`] for ticks as instructions under
//! QEMU.
//!
//! The reference trajectory is the paper's Section 4, compiled in as a
//! [`PhasedSines`] (integer phase, `f32`: no double precision on the target).
#![no_std]
#![no_main]
#![deny(unsafe_op_in_unsafe_fn)]

mod board;
mod clock;
mod log;
mod stack;

use board::{Active, Board, PanicPipe};
use cortex_m_rt::entry;
use tsmc_core::{PhasedSines, TwoLinkParams};
use tsmc_proto::{encode, status, Command, Message, Node, Outbox, MAX_FRAME};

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

/// Section 4's reference, computed by the compiler: integer phase and `f32` on the
/// target, the same bits as the host's `f32` runs (`tsmc_proto::node::Reference`).
const SECTION4: PhasedSines<2, 2> = PhasedSines::section4();

/// Parks the core for good (the host's drive timeout holds zero torque from then on).
fn park() -> ! {
    loop {
        cortex_m::asm::wfi();
    }
}

/// The node of this build.
type FwNode = Node<f32, Model, PhasedSines<2, 2>, 2, Q>;

#[entry]
fn main() -> ! {
    // The node (its decoder, encoding buffers and controller, 2.6 KB) and the outbox
    // live in statics, which cortex-m-rt hands to the entry function once as
    // `&'static mut`: the stack holds call frames only.
    // (`MaybeUninit`, so that it is .bss: an `Option`'s `None` is not all zeros and would
    // put a 3.5 KB image of it in flash)
    static mut NODE: core::mem::MaybeUninit<FwNode> = core::mem::MaybeUninit::uninit();
    static mut OUT: Outbox = Outbox::new();
    let Some(mut core) = cortex_m::Peripherals::take() else {
        // taken once, at reset: cannot fail; park safely if it ever did
        park()
    };
    clock::start(&mut core.SYST);
    stack::paint();
    #[cfg(feature = "mps2")]
    let board = Active::init(&mut core);
    #[cfg(any(feature = "f405", feature = "g431"))]
    let Some(board) = Active::init(&mut core) else {
        park()
    };
    let node = NODE.write(Node::new(model(), SECTION4));
    run(board, node, OUT)
}

/// The node's loop on `board`: bytes in, replies out, the watchdog ticked once a control
/// period of SysTick time.
fn run<B: Board>(mut board: B, node: &mut FwNode, out: &mut Outbox) -> ! {
    let mut frames: u32 = 0;
    let mut rx = [0u8; 64];
    let mut next_tick: Option<u32> = None;
    let mut rx_extra: u32 = 0;
    log::started();
    let mut was = (None, None);
    // bytes held in `rx`, across passes: the node is handed a frame once it is complete
    // (or the buffer full), not a call a byte as the bytes trickle in
    let mut held = 0;
    loop {
        let started = clock::now();
        let mut took = false;
        let mut complete = false;
        while let Some(slot) = rx.get_mut(held).filter(|_| board.frame_waiting()) {
            match board.try_read() {
                Some(b) => {
                    *slot = b;
                    held += 1;
                    took = true;
                    if b == 0 {
                        complete = true; // answer it before reading on
                        break;
                    }
                }
                None => break,
            }
        }
        if complete || held == rx.len() {
            if let Some(bytes) = rx.get(..held) {
                node.receive_timed(bytes, out, clock::now);
            }
            held = 0;
        }
        // the node's watchdog: one tick a control period of SysTick time
        let configured = node.period_us();
        let period = configured.map_or(u32::MAX, |us| us.saturating_mul(B::TICKS_PER_US));
        if configured.is_some() {
            let now = clock::now();
            let due = *next_tick.get_or_insert(now.wrapping_add(period));
            if now.wrapping_sub(due) < u32::MAX / 2 {
                node.tick(out);
                next_tick = Some(due.wrapping_add(period));
            }
        }
        if node.faulted() {
            board.safe_state();
        }
        for &b in out.iter() {
            board.write(b);
        }
        out.clear();
        // The period's parts, if this pass handled a measurement (the node knows). The
        // receive part also counts the passes that only took bytes of it from the
        // receiver, and the receive interrupt's time.
        let ended = clock::now();
        rx_extra = rx_extra.wrapping_add(board.take_rx_ticks());
        if node.end_period(started, ended, rx_extra, period) || complete {
            // a period ended, or a frame that was not a measurement (a Hello, a
            // heartbeat) did: that work belongs to no control period
            rx_extra = 0;
        } else if took {
            rx_extra = rx_extra.wrapping_add(ended.wrapping_sub(started));
        }
        // the handshake and the faults, as they change (nothing a pass otherwise),
        // outside the measured period
        let now_state = (node.period_us(), node.fault());
        if now_state != was {
            log::state(now_state.0, now_state.1);
            was = now_state;
        }
        // the stack scan walks up to 4 K words: once in 1024 frames (and at the start),
        // after the replies are out, outside the measured period
        if complete {
            frames = frames.wrapping_add(1);
            if frames % 1024 == 1 {
                node.set_stack_bytes(stack::used());
            }
        }
    }
}

/// On a panic the outputs go to the safe state: one zero-torque command with every
/// fault bit set, then the core parks (a real drive would also cut its PWM here). The
/// host's drive timeout holds zero torque from then on.
#[panic_handler]
fn panic(_: &core::panic::PanicInfo) -> ! {
    let mut buf = [0u8; MAX_FRAME];
    let safe = Message::<2, Q>::Command(Command {
        torque: [0.0; 2],
        status: status::WATCHDOG | status::REJECTED,
    });
    if let Ok(n) = encode(u32::MAX, &safe, &mut buf) {
        if let Some(bytes) = buf.get(..n) {
            Active::panic_write(bytes);
        }
    }
    park()
}
