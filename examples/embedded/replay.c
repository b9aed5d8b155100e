/* The test firmware: every law's torques at the recorded closed-loop states (states.h, written by
 * the host test), printed as the doubles' bit patterns for the host to compare, then the SysTick
 * counts of 100 control steps per law and of a calibration loop of known length. */
#include <stdint.h>

#include "bipedpbc/control.h"
#include "board.h"
#include "rabbit_gait.h"
#include "states.h" /* kStateCount, kStates[kStateCount][10] = (q, dq) */

static bipedpbc_controller law;
void systick_handler(void) {}
void read_encoders(double q[5], double dq[5]) { (void)q, (void)dq; }
void write_torques(const double u[4]) { (void)u; }

static uint32_t elapsed(uint32_t start) { return (start - board_ticks()) & 0xFFFFFFu; }

int main(void) {
  static const char* tags[4] = {"U0", "U1", "U2", "U3"};
  bipedpbc_output out;
  board_start_ticks(0x1000000u, 0); /* free-running 24-bit count */
  for (int k = 0; k < 4; ++k) {
    if (bipedpbc_controller_init(&law, (bipedpbc_law)k, &rabbit_parameters, &rabbit_constraints,
                                 rabbit_gains[k][0], rabbit_gains[k][1]) != BIPEDPBC_OK)
      return 10 + k;
    for (int i = 0; i < kStateCount; ++i) {
      if (bipedpbc_controller_compute(&law, kStates[i], kStates[i] + 5, &out) != BIPEDPBC_OK) return 20 + k;
      print_hex(tags[k], out.u, 4);
    }
    const uint32_t start = board_ticks();
    for (int i = 0; i < kStateCount; ++i) bipedpbc_controller_compute(&law, kStates[i], kStates[i] + 5, &out);
    const double counts = (double)elapsed(start);
    print_hex(k == 0 ? "T0" : k == 1 ? "T1" : k == 2 ? "T2" : "T3", &counts, 1);
  }
  /* Calibration: 2 instructions (subs, bne) per iteration. */
  const uint32_t start = board_ticks();
  uint32_t n = 200000;
  __asm volatile("1: subs %0, %0, #1\n bne 1b" : "+r"(n));
  const double calibration[2] = {(double)elapsed(start), 400000.0};
  print_hex("C", calibration, 2);
  board_print("END\n");
  return 0;
}
