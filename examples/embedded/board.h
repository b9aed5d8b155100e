/* What the examples need of the board: a console and an exit (semihosting), SysTick, and for the
 * control loop the encoders and the motor drivers (board_qemu.c fakes them for QEMU). */
#ifndef BOARD_H
#define BOARD_H
#include <stdint.h>

void board_print(const char* text);
void board_exit(int code);
void board_start_ticks(uint32_t reload, int interrupt); /* SysTick period `reload` counts */
uint32_t board_ticks(void);                             /* SysTick's current (down-)count */
void systick_handler(void);

void read_encoders(double q[5], double dq[5]);
void write_torques(const double u[4]);
void print_hex(const char* tag, const double* values, int n); /* the doubles' bit patterns */
#endif
