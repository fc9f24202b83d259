//! # tsmc-fw
//!
//! The controller node of `tsmc-proto` as Cortex-M4F firmware, on one of two boards
//! ([`board`]): QEMU's `mps2-an386` (feature `mps2`, the default) or the STM32F405 of
//! ODrive v3 (feature `f405`; under QEMU's `netduinoplus2` with the `qemu` feature).
//! The board gives a byte pipe and a clock; everything else is the node code the host's
//! emulation runs too, with `tsmc-core` in f32 on the FPU.
//!
//! The node runs event-triggered (each measurement stepped as it arrives: lock-step
//! processor in the loop) or, when the host's `Hello` asks for it, time-triggered in a
//! periodic interrupt at the `Hello`'s period, as a motor controller runs: see
//! [`control`].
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
mod control;
mod log;
mod stack;

use board::{Active, Board, PanicPipe};
use cortex_m::peripheral::scb::SystemHandler;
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
pub type FwNode = Node<f32, Model, PhasedSines<2, 2>, 2, Q>;

#[entry]
fn main() -> ! {
    // The node (its decoder, encoding buffers and controller, 2.6 KB) and the outbox
    // live in statics, which cortex-m-rt hands to the entry function once as
    // `&'static mut`: the stack holds call frames only.
    // (`MaybeUninit`, so that it is .bss: an `Option`'s `None` is not all zeros and would
    // put a 3.5 KB image of it in flash)
    static mut NODE: core::mem::MaybeUninit<FwNode> = core::mem::MaybeUninit::uninit();
    static mut OUT: Outbox = Outbox::new();
    static mut STATION: core::mem::MaybeUninit<control::Station> = core::mem::MaybeUninit::uninit();
    let Some(mut core) = cortex_m::Peripherals::take() else {
        // taken once, at reset: cannot fail; park safely if it ever did
        park()
    };
    clock::start(&mut core.SYST);
    stack::paint();
    let Some(board) = Active::init(&mut core) else {
        park()
    };
    // the control step (PendSV, time-triggered) below everything; SysTick, which keeps
    // the clock and pends it, and the receive interrupt above it
    // SAFETY: priorities are not used for critical sections anywhere in this firmware
    unsafe { core.SCB.set_priority(SystemHandler::PendSV, 0xFF) };
    let max_period_us = (clock::FREE + 1) / <Active as Board>::TICKS_PER_US;
    let node = NODE.write(Node::new(model(), SECTION4));
    node.limit_sampled_period(max_period_us);
    if !<Active as Board>::TIMED {
        node.withdraw_options(tsmc_proto::options::SAMPLED);
    }
    control::run(STATION.write(control::Station::new(board, node, OUT)))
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
