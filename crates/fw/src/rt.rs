//! Minimal Cortex-M4F runtime: vector table, reset handler (RAM initialisation, FPU enable),
//! stack painting for the peak-stack measurement, fault and panic handlers.

use core::ptr::{addr_of, addr_of_mut};

unsafe extern "C" {
    static mut __sbss: u32;
    static mut __ebss: u32;
    static mut __sdata: u32;
    static mut __edata: u32;
    static __sidata: u32;
}

/// Coprocessor access control register (ARMv7-M ARM B3.2.20).
const CPACR: *mut u32 = 0xE000_ED88 as *mut u32;
/// Word written over the free stack before the measured code runs.
const PAINT: u32 = 0xA5A5_A5A5;

/// Reset, NMI, HardFault, MemManage, BusFault, UsageFault, 4 reserved, SVCall, DebugMonitor,
/// reserved, PendSV, SysTick: everything but reset halts.
#[unsafe(link_section = ".vector_table.exceptions")]
#[unsafe(no_mangle)]
pub static VECTORS: [unsafe extern "C" fn() -> !; 15] = {
    let mut v: [unsafe extern "C" fn() -> !; 15] = [Fault; 15];
    v[0] = Reset;
    v
};

/// Zeroes `.bss` and copies `.data` from flash.
///
/// # Safety
/// Must run once, first, before anything reads a static.
unsafe fn init_ram() {
    // SAFETY: the linker script defines word-aligned bounds with start ≤ end.
    unsafe {
        let mut p = addr_of_mut!(__sbss);
        while p < addr_of_mut!(__ebss) {
            p.write_volatile(0);
            p = p.add(1);
        }
        let (mut d, mut s) = (addr_of_mut!(__sdata), addr_of!(__sidata));
        while d < addr_of_mut!(__edata) {
            d.write_volatile(s.read());
            d = d.add(1);
            s = s.add(1);
        }
    }
}

/// Reset handler: RAM, full access to CP10/CP11 (the FPU), then [`crate::main`]. Uses no
/// floating point itself, so no FP instruction runs before the FPU is on.
///
/// # Safety
/// Called by the hardware only (vector table).
#[unsafe(no_mangle)]
pub unsafe extern "C" fn Reset() -> ! {
    // SAFETY: first code after reset; single thread of execution; CPACR is architectural.
    unsafe {
        init_ram();
        CPACR.write_volatile(CPACR.read_volatile() | (0xF << 20));
        core::arch::asm!("dsb", "isb", options(nostack, preserves_flags));
    }
    crate::main()
}

/// The current stack pointer.
#[inline(always)]
pub fn stack_pointer() -> usize {
    let sp: usize;
    // SAFETY: reads a register.
    unsafe { core::arch::asm!("mov {}, sp", out(reg) sp, options(nomem, nostack, preserves_flags)) };
    sp
}

/// Paints the free stack from the end of `.bss` up to 64 bytes below the current stack pointer
/// and returns that top, the reference of [`stack_peak`].
#[inline(never)]
pub fn paint_stack() -> usize {
    let top = (stack_pointer() - 64) & !3;
    let mut p = addr_of_mut!(__ebss);
    // SAFETY: words between the end of .bss and `top` are unused stack.
    unsafe {
        while (p as usize) < top {
            p.write_volatile(PAINT);
            p = p.add(1);
        }
    }
    top
}

/// Bytes of stack used below `top` (from [`paint_stack`]) since the painting: the distance to
/// the lowest word no longer holding the paint.
pub fn stack_peak(top: usize) -> u32 {
    let mut p = addr_of!(__ebss);
    // SAFETY: reads the painted region only.
    unsafe {
        while (p as usize) < top && p.read_volatile() == PAINT {
            p = p.add(1);
        }
    }
    (top - p as usize) as u32
}

/// Fault handler: stops (the host's read times out).
///
/// # Safety
/// Called by the hardware only.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn Fault() -> ! {
    halt()
}

/// Parks the core.
pub fn halt() -> ! {
    loop {
        core::hint::spin_loop();
    }
}

#[panic_handler]
fn panic(_: &core::panic::PanicInfo) -> ! {
    halt()
}
