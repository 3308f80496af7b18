/// \file startup.cpp
/// Minimal Cortex-M4F startup for the firmware test images (tests/target/mps2_an386.ld): the
/// vector table, a reset handler that enables the FPU, copies .data, clears .bss, runs the static
/// constructors (there should be none) and firmware_main(), then ends the emulation through
/// semihosting.

#include <cstdint>

#include "semihosting.hpp"

extern "C" {
extern std::uint32_t __data_load[], __data_start[], __data_end[], __bss_start[], __bss_end[];
extern std::uint32_t __stack_top[];
using InitFunction = void (*)();
extern InitFunction __init_array_start[], __init_array_end[];
int firmware_main();  // the program (C++ forbids calling main)
[[noreturn]] void balcal_reset_handler();
[[noreturn]] void balcal_fault_handler();
}

namespace {

using Handler = void (*)();

struct VectorTable {
  std::uint32_t* stack_top;
  Handler handlers[15];
};

}  // namespace

// Reset, then NMI, HardFault, MemManage, BusFault, UsageFault and the rest: every fault ends the
// run with a failure (QEMU exits 1) instead of hanging.
[[gnu::section(".vectors"), gnu::used]] extern const VectorTable balcal_vector_table = {
    __stack_top,
    {balcal_reset_handler, balcal_fault_handler, balcal_fault_handler, balcal_fault_handler,
     balcal_fault_handler, balcal_fault_handler, balcal_fault_handler, balcal_fault_handler,
     balcal_fault_handler, balcal_fault_handler, balcal_fault_handler, balcal_fault_handler,
     balcal_fault_handler, balcal_fault_handler, balcal_fault_handler}};

extern "C" void balcal_fault_handler() {
  balcal::target::Line().text("FAULT").write();
  balcal::target::exit(false);
}

extern "C" void balcal_reset_handler() {
  // CPACR: full access to coprocessors 10 and 11 (the FPU) before any floating-point instruction.
  auto* const cpacr = reinterpret_cast<volatile std::uint32_t*>(0xE000ED88u);
  *cpacr = *cpacr | (0xFu << 20);
  asm volatile("dsb\n\tisb" ::: "memory");
  for (std::uint32_t *src = __data_load, *dst = __data_start; dst < __data_end;) *dst++ = *src++;
  for (std::uint32_t* dst = __bss_start; dst < __bss_end;) *dst++ = 0;
  for (InitFunction* f = __init_array_start; f < __init_array_end; ++f) (*f)();
  balcal::target::exit(firmware_main() == 0);
}
