/* The walker's sensors and motors on QEMU, which has neither: the encoders read a fixed
 * mid-stance state, and after 200 control steps the last torques are printed and the run ends. */
#include "board.h"

static int steps;

void read_encoders(double q[5], double dq[5]) {
  static const double q0[5] = {0.45, 0.15, 0.3, 0.4, 0.05}, dq0[5] = {0.2, -1.0, 0.1, 0.5, 0.8};
  for (int i = 0; i < 5; ++i) q[i] = q0[i], dq[i] = dq0[i];
}

void write_torques(const double u[4]) {
  if (++steps < 200) return;
  print_hex("U", u, 4);
  board_print("200 control steps at 1 kHz\n");
  board_exit(0);
}
