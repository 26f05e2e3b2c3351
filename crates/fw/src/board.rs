//! The two peripherals the firmware uses on the MPS2 AN386: CMSDK APB UART0 (the transport to the
//! host, QEMU `-serial`) and the SysTick timer (step timing; under QEMU `-icount shift=0` one
//! instruction advances the virtual clock by 1 ns and SysTick counts the 25 MHz CPU clock).

/// CMSDK APB UART0 base address (AN386 memory map).
const UART0: usize = 0x4000_4000;
const DATA: *mut u32 = UART0 as *mut u32;
const STATE: *mut u32 = (UART0 + 0x04) as *mut u32;
const CTRL: *mut u32 = (UART0 + 0x08) as *mut u32;
const BAUDDIV: *mut u32 = (UART0 + 0x10) as *mut u32;
const STATE_TX_FULL: u32 = 1;
const STATE_RX_FULL: u32 = 2;

/// SysTick control/status, reload and current value (ARMv7-M ARM B3.3).
const SYST_CSR: *mut u32 = 0xE000_E010 as *mut u32;
const SYST_RVR: *mut u32 = 0xE000_E014 as *mut u32;
const SYST_CVR: *mut u32 = 0xE000_E018 as *mut u32;

/// Enables UART0 transmitter and receiver and starts SysTick free-running on the CPU clock.
pub fn init() {
    // SAFETY: memory-mapped registers of the AN386; single thread of execution.
    unsafe {
        BAUDDIV.write_volatile(16);
        CTRL.write_volatile(0b11);
        SYST_RVR.write_volatile(0x00FF_FFFF);
        SYST_CVR.write_volatile(0);
        SYST_CSR.write_volatile(0b101);
    }
}

/// Blocks until a byte arrives.
pub fn read_byte() -> u8 {
    // SAFETY: as in `init`.
    unsafe {
        while STATE.read_volatile() & STATE_RX_FULL == 0 {}
        DATA.read_volatile() as u8
    }
}

/// Sends bytes, waiting while the transmit buffer is full.
pub fn write(bytes: &[u8]) {
    for &b in bytes {
        // SAFETY: as in `init`.
        unsafe {
            while STATE.read_volatile() & STATE_TX_FULL != 0 {}
            DATA.write_volatile(u32::from(b));
        }
    }
}

/// SysTick current value (a 24-bit down counter).
#[inline(always)]
pub fn ticks() -> u32 {
    // SAFETY: as in `init`.
    unsafe { SYST_CVR.read_volatile() }
}

/// Ticks elapsed from `start` to `end` (both from [`ticks`], less than one wrap apart).
#[inline(always)]
pub fn elapsed(start: u32, end: u32) -> u32 {
    start.wrapping_sub(end) & 0x00FF_FFFF
}

/// Ticks taken by a loop of `2 n + 1` instructions (`subs` + `bne` per iteration): the
/// instructions-per-tick calibration the host reads from [`dtc::link::Stats`].
#[inline(never)]
pub fn calibrate(n: u32) -> u32 {
    let t0 = ticks();
    // SAFETY: a register-only countdown loop.
    unsafe {
        core::arch::asm!("2:", "subs {0}, #1", "bne 2b", inout(reg) n => _, options(nomem, nostack));
    }
    elapsed(t0, ticks())
}
