//! STM32G431 (the MCU of ST's B-G431B-ESC1 motor-control board: Cortex-M4F at 170 MHz,
//! 128 KB flash, 32 KB SRAM, CORDIC), on `stm32g4xx-hal`. **Built in CI, not run**: QEMU
//! models no STM32G4, and no board is attached here.
//!
//! - **UART**: USART2 on PB3 (TX) / PB4 (RX), the board's ST-LINK virtual COM port,
//!   115,200 baud 8N1, polled.
//! - **Clock**: the 16 MHz HSI through the PLL (÷4 ×85 ÷2) to 170 MHz, with the
//!   regulator's boost mode that 170 MHz needs (RM0440 §6.1.5, §7.2.7), set up by
//!   register here rather than by the HAL's `Rcc::freeze`, which reads the voltage
//!   scale back at run time and keeps a `todo!()` for states a reset never leaves (a
//!   panic path). USART2 is clocked from the HSI16 kernel clock, so the HAL's baud
//!   divider for its default 16 MHz clocks stays right whatever the core clock.
//!   SysTick on the core clock.
//! - **Safe state**: this firmware drives no power stage (the board's TIM1 PWM and gate
//!   drivers are left in their reset state, off), so the safe state is the zero-torque
//!   command the node sends.

use stm32g4xx_hal::gpio::gpiob::{PB3, PB4};
use stm32g4xx_hal::gpio::AF7;
use stm32g4xx_hal::prelude::*;
use stm32g4xx_hal::rcc::RccExt;
use stm32g4xx_hal::serial::{FullConfig, Serial};
use stm32g4xx_hal::stm32;

use super::{Board, PanicPipe};

type Uart = Serial<stm32::USART2, PB3<AF7>, PB4<AF7>>;

/// The STM32G431 board.
pub struct G431 {
    uart: Uart,
}

/// 170 MHz from the 16 MHz HSI: PLL ÷4 ×85 ÷2, boost mode, 4 flash wait states; the
/// AHB at ÷2 across the switch as RM0440 asks for a jump above 80 MHz; USART2 on HSI16.
fn clock_170mhz(dp: &stm32::Peripherals) {
    let (rcc, pwr, flash) = (&dp.RCC, &dp.PWR, &dp.FLASH);
    rcc.apb1enr1().modify(|_, w| w.pwren().set_bit());
    // SAFETY (every `bits` below): values the reference manual defines for the field
    flash
        .acr()
        .modify(|_, w| unsafe { w.latency().bits(4) }.prften().set_bit());
    while flash.acr().read().latency().bits() != 4 {}
    pwr.cr5().modify(|_, w| w.r1mode().clear_bit()); // boost
    rcc.pllcfgr().write(|w| unsafe {
        w.pllsrc()
            .bits(0b10) // HSI16
            .pllm()
            .bits(3) // ÷4
            .plln()
            .bits(85)
            .pllr()
            .bits(0) // ÷2
            .pllren()
            .set_bit()
    });
    rcc.cr().modify(|_, w| w.pllon().set_bit());
    while rcc.cr().read().pllrdy().bit_is_clear() {}
    rcc.cfgr()
        .modify(|_, w| unsafe { w.hpre().bits(0b1000).sw().bits(0b11) }); // AHB ÷2, PLL
    while rcc.cfgr().read().sws().bits() != 0b11 {}
    cortex_m::asm::delay(200); // ≥ 1 µs at 85 MHz before the AHB goes to ÷1
    rcc.cfgr().modify(|_, w| unsafe { w.hpre().bits(0) });
    rcc.ccipr()
        .modify(|_, w| unsafe { w.usart2sel().bits(0b10) }); // HSI16
}

impl G431 {
    /// Clocks and USART2. `None` only if the device peripherals were already taken or
    /// the UART refused its configuration (neither can happen at reset).
    pub fn init(_core: &mut cortex_m::Peripherals) -> Option<Self> {
        let dp = stm32::Peripherals::take()?;
        clock_170mhz(&dp);
        // the HAL's view of the clocks: its 16 MHz default, which is USART2's kernel
        // clock (the only clock it computes with here)
        let mut rcc = dp.RCC.constrain();
        let gpiob = dp.GPIOB.split(&mut rcc);
        let uart = dp
            .USART2
            .usart(
                gpiob.pb3.into_alternate(),
                gpiob.pb4.into_alternate(),
                FullConfig::default().baudrate(115_200.bps()),
                &mut rcc,
            )
            .ok()?;
        Some(G431 { uart })
    }
}

impl Board for G431 {
    const TICKS_PER_US: u32 = 170;

    fn try_read(&mut self) -> Option<u8> {
        embedded_hal_02::serial::Read::read(&mut self.uart).ok()
    }

    fn write(&mut self, byte: u8) {
        let _ = nb::block!(embedded_hal_02::serial::Write::write(&mut self.uart, byte));
    }

    fn safe_state(&mut self) {}
}

impl PanicPipe for G431 {
    fn panic_write(bytes: &[u8]) {
        // SAFETY: USART2's registers, after the board configured it; the panic handler
        // is the only code running.
        let usart = unsafe { &*stm32::USART2::ptr() };
        for &b in bytes {
            while usart.isr().read().txe().bit_is_clear() {}
            usart.tdr().write(|w| unsafe { w.tdr().bits(u16::from(b)) });
        }
    }
}
