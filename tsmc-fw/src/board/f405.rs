//! STM32F405 (the MCU of ODrive v3: Cortex-M4F at 168 MHz, 1 MB flash, 128 KB SRAM +
//! 64 KB CCM), on `stm32f4xx-hal`.
//!
//! - **UART**: USART2 on PA2 (TX) / PA3 (RX), ODrive v3's `UART_A` (GPIO1/GPIO2), 115,200
//!   baud 8N1. Received bytes are taken by the RXNE interrupt into a ring buffer
//!   ([`heapless::spsc::Queue`]) so that none is lost while the control step runs; the
//!   transmitter is polled.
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
use core::sync::atomic::{AtomicU32, Ordering};

use critical_section::Mutex;
use heapless::spsc::{Consumer, Producer, Queue};
use stm32f4xx_hal::gpio::{Output, Pin, PushPull};
use stm32f4xx_hal::pac::{self, interrupt};
use stm32f4xx_hal::prelude::*;
use stm32f4xx_hal::rcc::Config;
use stm32f4xx_hal::serial::{self, Event, Tx};

use super::{Board, PanicPipe};

/// The receive ring: room for 1,023 bytes (two of the longest frames), far more than
/// arrive in one control period.
const RX_RING: usize = 1024;

static mut RX_QUEUE: Queue<u8, RX_RING> = Queue::new();
/// The interrupt's end of the ring, handed over once at init; the handler moves it into
/// its own state on its first run.
static RX_HANDOFF: Mutex<Cell<Option<Producer<'static, u8, RX_RING>>>> =
    Mutex::new(Cell::new(None));

/// Delimiters (`0x00`) received and not yet read: whole frames waiting in the ring.
static FRAMES_WAITING: AtomicU32 = AtomicU32::new(0);

/// SysTick ticks spent in the receive interrupt, taken by [`Board::take_rx_ticks`].
static RX_TICKS: AtomicU32 = AtomicU32::new(0);

/// ODrive v3's gate-driver enable.
type EnGate = Pin<'B', 12, Output<PushPull>>;

/// The STM32F405 board.
pub struct F405 {
    tx: Tx<pac::USART2, u8>,
    rx: Consumer<'static, u8, RX_RING>,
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
        // SAFETY: the one place the ring is borrowed, once, before its interrupt is
        // unmasked; from then on the interrupt owns the producer and this board the
        // consumer, which `spsc` makes safe to use concurrently.
        let queue: &'static mut Queue<u8, RX_RING> = unsafe { &mut *addr_of_mut!(RX_QUEUE) };
        let (producer, consumer) = queue.split();
        critical_section::with(|cs| RX_HANDOFF.borrow(cs).set(Some(producer)));
        // SAFETY: the handler below is ready and its state initialised.
        unsafe { cortex_m::peripheral::NVIC::unmask(pac::Interrupt::USART2) };
        Some(F405 {
            tx,
            rx: consumer,
            en_gate,
        })
    }
}

#[interrupt]
fn USART2() {
    // the handler's own end of the ring (cortex-m-rt gives it as `&mut`, to this
    // handler only): no critical section a byte
    static mut PRODUCER: Option<Producer<'static, u8, RX_RING>> = None;
    let start = crate::clock::raw();
    if PRODUCER.is_none() {
        *PRODUCER = critical_section::with(|cs| RX_HANDOFF.borrow(cs).take());
    }
    // SAFETY: reads of USART2's status and data registers; reading SR then DR clears
    // RXNE and an overrun, which is what this handler is for.
    let usart = unsafe { &*pac::USART2::ptr() };
    let sr = usart.sr().read();
    if sr.rxne().bit_is_set() || sr.ore().bit_is_set() {
        let byte = usart.dr().read().dr().bits() as u8;
        // a byte with no room is dropped; the frame it belonged to then fails its CRC
        // and the node counts it (the main loop drains the ring every pass, so 1,023
        // bytes of room are never used up by a host that waits for replies)
        if let Some(p) = PRODUCER.as_mut() {
            if p.enqueue(byte).is_ok() && byte == 0 {
                FRAMES_WAITING.fetch_add(1, Ordering::Relaxed);
            }
        }
    }
    RX_TICKS.fetch_add(crate::clock::raw_since(start), Ordering::Relaxed);
}

impl Board for F405 {
    const TICKS_PER_US: u32 = 168;

    fn try_read(&mut self) -> Option<u8> {
        let b = self.rx.dequeue();
        if b == Some(0) {
            FRAMES_WAITING.fetch_sub(1, Ordering::Relaxed);
        }
        b
    }

    fn frame_waiting(&self) -> bool {
        FRAMES_WAITING.load(Ordering::Relaxed) > 0
    }

    fn write(&mut self, byte: u8) {
        let _ = nb::block!(embedded_hal_nb::serial::Write::write(&mut self.tx, byte));
    }

    fn take_rx_ticks(&mut self) -> u32 {
        RX_TICKS.swap(0, Ordering::Relaxed)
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
