//! STM32F405 (the MCU of ODrive v3: Cortex-M4F at 168 MHz, 1 MB flash, 128 KB SRAM +
//! 64 KB CCM), on `stm32f4xx-hal`.
//!
//! - **UART**: USART2 on PA2 (TX) / PA3 (RX), ODrive v3's `UART_A` (GPIO1/GPIO2), 115,200
//!   baud 8N1. Received bytes are taken by the RXNE interrupt into a ring buffer
//!   ([`heapless::spsc::Queue`]) so that none is lost while the control step runs; bytes
//!   to send go into a second ring that the same interrupt drains while the transmit
//!   register is empty (TXE), so a reply never waits for the line: 30 bytes at 115,200
//!   baud take 2.6 ms, longer than a control period. The loop starts each transmission by
//!   pending the interrupt (QEMU's USART model sends each byte at once, so there the
//!   pended interrupt sends them all).
//! - **Clock**: on silicon, the 8 MHz crystal through the PLL to 168 MHz (flash wait
//!   states and bus prescalers set by the HAL). QEMU's `netduinoplus2` does not model
//!   RCC (it reads 0, so the HSE and PLL ready bits never come): the `qemu` feature keeps
//!   the firmware on the 16 MHz HSI. A silicon build started under QEMU waits for the
//!   crystal for ever; the firmware does not detect QEMU at run time (the HSI-ready bit
//!   would tell, reading 1 on silicon and 0 under QEMU) because a clock configuration
//!   chosen at run time keeps the HAL's clock assertions, a panic path, in the binary.
//!   QEMU's SysTick counts at the 168 MHz it models whatever RCC says.
//! - **Safe state**: PB12 low, ODrive v3's `EN_GATE` (the DRV8301 gate drivers off).
//!   This firmware sends torque over the UART and never drives the power stage, so the
//!   pin stays low; a drive that adds PWM raises it once configured and this lowers it.
//!
//! Under QEMU the first `-serial` is USART1, the second USART2: the host starts QEMU
//! with `-serial null -serial tcp:…`.

use core::cell::Cell;
use core::ptr::addr_of_mut;

use critical_section::Mutex;
use heapless::spsc::{Consumer, Producer, Queue};
use stm32f4xx_hal::gpio::{Output, Pin, PushPull};
use stm32f4xx_hal::pac;
use stm32f4xx_hal::prelude::*;
use stm32f4xx_hal::rcc::Config;
use stm32f4xx_hal::serial::{self, Event, Tx};

use super::rx::{Filler, Rx};
use super::{Board, PanicPipe};

/// The transmit ring: a period's replies with room to spare (a Command, a Telemetry and
/// a Fault are under 200 bytes on the two-link and planar builds, 512 bytes; on a
/// spatial build the Telemetry of up to 84 estimates is 400, and the ring is a frame's
/// 2,048).
const TX_RING: usize = tsmc_proto::MAX_FRAME;

static mut TX_QUEUE: Queue<u8, TX_RING> = Queue::new();
/// The interrupt's end of the transmit ring, handed over as the receive ring's is.
static TX_HANDOFF: Mutex<Cell<Option<Consumer<'static, u8, TX_RING>>>> =
    Mutex::new(Cell::new(None));
/// ODrive v3's gate-driver enable.
type EnGate = Pin<'B', 12, Output<PushPull>>;

/// The STM32F405 board.
pub struct F405 {
    /// The transmitter, kept configured; the interrupt writes its data register.
    _tx: Tx<pac::USART2, u8>,
    tx: Producer<'static, u8, TX_RING>,
    rx: Rx,
    en_gate: EnGate,
}

impl F405 {
    /// Clocks, USART2 with its receive interrupt, and the safe-state pin. `None` only if
    /// the device peripherals were already taken or the UART refused its configuration
    /// (neither can happen at reset).
    pub fn init(_core: &mut cortex_m::Peripherals) -> Option<Self> {
        let dp = pac::Peripherals::take()?;
        // a configuration known at build time: the HAL's clock assertions then fold
        // away (one chosen at run time, as a fall-back to the HSI when its ready bit
        // reads 0 would be, keeps them, and with them a panic path)
        #[cfg(not(feature = "qemu"))]
        let mut rcc = dp.RCC.freeze(Config::hse(8.MHz()).sysclk(168.MHz()));
        #[cfg(feature = "qemu")]
        let mut rcc = dp.RCC.freeze(Config::hsi());
        let gpioa = dp.GPIOA.split(&mut rcc);
        let gpiob = dp.GPIOB.split(&mut rcc);
        let mut en_gate = gpiob.pb12.into_push_pull_output();
        en_gate.set_low();
        let mut uart = dp
            .USART2
            .serial(
                (gpioa.pa2, gpioa.pa3),
                serial::Config::default().baudrate(115_200.bps()),
                &mut rcc,
            )
            .ok()?;
        uart.listen(Event::RxNotEmpty);
        let (tx, _rx) = uart.split();
        let rx = Rx::split()?;
        // SAFETY: as for the receive ring: borrowed once, here, before the interrupt runs
        let queue: &'static mut Queue<u8, TX_RING> = unsafe { &mut *addr_of_mut!(TX_QUEUE) };
        let (tx_in, tx_out) = queue.split();
        critical_section::with(|cs| TX_HANDOFF.borrow(cs).set(Some(tx_out)));
        // SAFETY: the handler below is ready and its state initialised.
        unsafe { cortex_m::peripheral::NVIC::unmask(pac::Interrupt::USART2) };
        Some(F405 {
            _tx: tx,
            tx: tx_in,
            rx,
            en_gate,
        })
    }
}

// USART2's interrupt: the trampoline that times it, around its work below
super::rx::timed_handler!(USART2, usart2);

/// USART2's interrupt work, called only from its trampoline: the received byte into
/// the ring, and the transmit ring into the data register.
extern "C" fn usart2() {
    // the handler's own state, touched by this function only (and it by the interrupt
    // only, which does not preempt itself): no critical section a byte
    static mut FILLER: Filler = Filler::new();
    static mut SENDING: Option<Consumer<'static, u8, TX_RING>> = None;
    // SAFETY: as said above: one context, never reentered
    let (filler, sending) = unsafe { (&mut *addr_of_mut!(FILLER), &mut *addr_of_mut!(SENDING)) };
    if sending.is_none() {
        *sending = critical_section::with(|cs| TX_HANDOFF.borrow(cs).take());
    }
    // SAFETY: reads of USART2's status and data registers; reading SR then DR clears
    // RXNE and an overrun, which is what this handler is for.
    let usart = unsafe { &*pac::USART2::ptr() };
    let sr = usart.sr().read();
    if sr.rxne().bit_is_set() || sr.ore().bit_is_set() {
        filler.put(usart.dr().read().dr().bits() as u8);
    }
    // transmit while the data register is empty and bytes wait; the TXE interrupt goes
    // on while bytes are left, off once the ring is empty (only this handler writes CR1
    // after init, so its read-modify-write races with nothing)
    if let Some(c) = sending.as_mut() {
        while c.ready() && usart.sr().read().txe().bit_is_set() {
            if let Some(b) = c.dequeue() {
                usart.dr().write(|w| w.dr().set(u16::from(b)));
            }
        }
        let more = c.ready();
        usart.cr1().modify(|_, w| w.txeie().bit(more));
    }
}

impl Board for F405 {
    const TICKS_PER_US: u32 = 168;

    fn try_read(&mut self) -> Option<u8> {
        self.rx.try_read()
    }

    fn frame_waiting(&self) -> bool {
        self.rx.frame_waiting()
    }

    /// Polled, for the event-triggered loop: once the ring is empty (the interrupt has
    /// sent the time-triggered loop's last bytes), straight to the data register.
    fn write(&mut self, byte: u8) {
        while self.tx.len() > 0 {}
        // SAFETY: USART2's status and data registers; with the ring empty the interrupt
        // writes nothing, so only this context writes the data register
        let usart = unsafe { &*pac::USART2::ptr() };
        while usart.sr().read().txe().bit_is_clear() {}
        usart.dr().write(|w| w.dr().set(u16::from(byte)));
    }

    const TIMED: bool = true;

    fn send(&mut self, bytes: &[u8]) -> usize {
        let mut n = 0;
        for &b in bytes {
            if self.tx.enqueue(b).is_err() {
                break;
            }
            n += 1;
        }
        if n > 0 {
            // start (or carry on) transmitting: the interrupt sends what the register
            // takes and leaves TXE's interrupt on for the rest
            cortex_m::peripheral::NVIC::pend(pac::Interrupt::USART2);
        }
        n
    }

    fn take_rx_ticks(&mut self) -> u32 {
        self.rx.take_ticks()
    }

    fn safe_state(&mut self) {
        self.en_gate.set_low();
    }
}

impl PanicPipe for F405 {
    fn panic_write(bytes: &[u8]) {
        // SAFETY: USART2's registers, after the board configured it; the panic handler
        // is the only code running.
        let usart = unsafe { &*pac::USART2::ptr() };
        for &b in bytes {
            while usart.sr().read().txe().bit_is_clear() {}
            usart.dr().write(|w| w.dr().set(u16::from(b)));
        }
        // SAFETY: GPIOB's output register; PB12 low is the safe state.
        let gpiob = unsafe { &*pac::GPIOB::ptr() };
        gpiob.bsrr().write(|w| w.br12().set_bit());
    }
}
