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
//! The host sends the arm's geometry and the reference trajectory after each handshake
//! (Geometry and Trajectory frames); the two-link builds fall back to the paper's
//! Section 4 arm and reference, compiled in as a [`PhasedSines`] (integer phase, `f32`:
//! no double precision on the target), and the planar builds of other sizes require
//! both.
#![no_std]
#![no_main]
#![deny(unsafe_op_in_unsafe_fn)]

mod board;
mod clock;
mod control;
mod log;
mod model;
mod stack;

use board::{Active, Board, PanicPipe};
use cortex_m::peripheral::scb::SystemHandler;
use cortex_m_rt::entry;
use model::{Model, BUILT_IN, N, NEEDS_SETUP, Q};
use tsmc_core::PhasedSines;
use tsmc_proto::{encode, status, Command, Message, Node, Outbox, MAX_FRAME};

/// Parks the core for good (the host's drive timeout holds zero torque from then on).
fn park() -> ! {
    loop {
        cortex_m::asm::wfi();
    }
}

/// The node of this build.
pub type FwNode = Node<f32, Model, PhasedSines<N, 2>, N, Q>;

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
    let Some(node) = init_node(NODE) else { park() };
    node.limit_sampled_period(max_period_us);
    if NEEDS_SETUP {
        node.require_setup();
    }
    if !<Active as Board>::TIMED {
        node.withdraw_options(tsmc_proto::options::SAMPLED);
    }
    control::run(STATION.write(control::Station::new(board, node, OUT)))
}

/// Builds the node in its static. Out of line, so that whatever temporaries building it
/// takes (a spatial build's node holds three 2 KB frame buffers) are off the stack
/// before the loop starts: inlined, they stayed in `main`'s frame, under every call
/// (5.6 KB measured on the `spatial7` build).
#[inline(never)]
fn init_node(slot: &'static mut core::mem::MaybeUninit<FwNode>) -> Option<&'static mut FwNode> {
    let model = model::model()?;
    Some(slot.write(Node::new(model, BUILT_IN)))
}

/// On a panic the outputs go to the safe state: one zero-torque command with every
/// fault bit set, then the core parks (a real drive would also cut its PWM here). The
/// host's drive timeout holds zero torque from then on.
#[panic_handler]
fn panic(_: &core::panic::PanicInfo) -> ! {
    let mut buf = [0u8; MAX_FRAME];
    let safe = Message::<N, Q>::Command(Command {
        torque: [0.0; N],
        status: status::WATCHDOG | status::REJECTED,
    });
    if let Ok(n) = encode(u32::MAX, &safe, &mut buf) {
        if let Some(bytes) = buf.get(..n) {
            Active::panic_write(bytes);
        }
    }
    park()
}
