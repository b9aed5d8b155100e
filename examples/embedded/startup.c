/* Start-up for a Cortex-M7 with FPU, written for this example: the vector table, a reset
 * handler that enables the FPU, copies .data, zeroes .bss and runs the constructors, and
 * ARM semihosting (a debugger's or QEMU's console) to print and exit. */
#include <stdint.h>

#include "board.h"

extern uint32_t _stack_top, _data_start, _data_end, _data_load, _bss_start, _bss_end;
extern void (*_init_array_start[])(void), (*_init_array_end[])(void);
int main(void);

void reset_handler(void);
static void fault_handler(void) { board_exit(3); }

__attribute__((section(".vectors"), used)) static void (*const vectors[16])(void) = {
    (void (*)(void))&_stack_top, reset_handler, fault_handler, fault_handler, fault_handler, fault_handler,
    fault_handler, 0, 0, 0, 0, fault_handler, fault_handler, 0, fault_handler, systick_handler};

void reset_handler(void) {
  volatile uint32_t* cpacr = (volatile uint32_t*)0xE000ED88u;
  *cpacr |= 0xFu << 20; /* CP10, CP11: full access to the FPU */
  __asm volatile("dsb\n isb");
  for (uint32_t *d = &_data_start, *s = &_data_load; d < &_data_end;) *d++ = *s++;
  for (uint32_t* b = &_bss_start; b < &_bss_end;) *b++ = 0;
  for (void (**f)(void) = _init_array_start; f < _init_array_end; ++f) (*f)();
  board_exit(main());
}

/* A pure virtual call cannot happen (every law is complete); stop if it ever does. */
void __cxa_pure_virtual(void) { board_exit(4); }

static int semihost(int op, const void* arg) {
  register int r0 __asm("r0") = op;
  register const void* r1 __asm("r1") = arg;
  __asm volatile("bkpt 0xAB" : "+r"(r0) : "r"(r1) : "memory");
  return r0;
}

void board_print(const char* text) { semihost(0x04, text); /* SYS_WRITE0 */ }

void board_exit(int code) {
  const uint32_t args[2] = {0x20026u, (uint32_t)code}; /* ADP_Stopped_ApplicationExit, code */
  for (;;) semihost(0x20, args);                       /* SYS_EXIT_EXTENDED */
}

/* SysTick: the core's 24-bit down-counter (QEMU: 25 MHz, one count per 40 instructions with
 * -icount shift=0). */
#define SYST_CSR (*(volatile uint32_t*)0xE000E010u)
#define SYST_RVR (*(volatile uint32_t*)0xE000E014u)
#define SYST_CVR (*(volatile uint32_t*)0xE000E018u)

void board_start_ticks(uint32_t reload, int interrupt) {
  SYST_RVR = reload - 1u;
  SYST_CVR = 0u;
  SYST_CSR = 0x5u | (interrupt ? 0x2u : 0u); /* processor clock, enabled (and its interrupt) */
}
uint32_t board_ticks(void) { return SYST_CVR; }

void print_hex(const char* tag, const double* values, int n) {
  static const char digits[] = "0123456789abcdef";
  char line[8 * 17 + 40];
  int k = 0;
  while (*tag && k < 30) line[k++] = *tag++;
  for (int i = 0; i < n && i < 8; ++i) {
    uint64_t bits;
    __builtin_memcpy(&bits, &values[i], sizeof bits);
    line[k++] = ' ';
    for (int d = 15; d >= 0; --d) line[k++] = digits[(bits >> (4 * d)) & 0xF];
  }
  line[k++] = '\n';
  line[k] = '\0';
  board_print(line);
}
