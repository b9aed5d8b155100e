/* The 1 kHz control loop as firmware would hold it: the law in static storage, set up once from
 * the exported tables (rabbit_gait.h, `bipedpbc export-gait --format c`), then at every SysTick:
 * read the encoders, compute, write the torques. A failed step holds zero torque and stops. */
#include "bipedpbc/control.h"
#include "board.h"
#include "rabbit_gait.h"

#define CONTROL_HZ 1000u
#define CORE_HZ 25000000u /* MPS2's clock; set it to your MCU's */

static bipedpbc_controller law;
static volatile uint32_t ticks;

void systick_handler(void) { ++ticks; }

int main(void) {
  if (bipedpbc_controller_init(&law, BIPEDPBC_IDA_PBC, &rabbit_parameters, &rabbit_constraints,
                               rabbit_gains[BIPEDPBC_IDA_PBC][0], rabbit_gains[BIPEDPBC_IDA_PBC][1]) != BIPEDPBC_OK)
    return 1;
  board_start_ticks(CORE_HZ / CONTROL_HZ, 1);
  uint32_t done = 0;
  for (;;) {
    while (ticks == done) __asm volatile("wfi"); /* sleep until the next millisecond */
    done = ticks;
    double q[5], dq[5];
    bipedpbc_output out;
    read_encoders(q, dq);
    if (bipedpbc_controller_compute(&law, q, dq, &out) != BIPEDPBC_OK) {
      static const double zero[4] = {0, 0, 0, 0};
      write_torques(zero);
      board_print("control step failed: torques off\n");
      return 2;
    }
    write_torques(out.u);
  }
}
