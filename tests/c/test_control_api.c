/* The C API of the embedded core, from C: set-up, a control step on the gait's orbit, and every
 * misuse a firmware author could make. Exit code 0 when every check holds. */
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "bipedpbc/control.h"
#include "rabbit_gait.h"

static int failures = 0;
#define CHECK(cond)                                                   \
  do {                                                                \
    if (!(cond)) {                                                    \
      fprintf(stderr, "%s:%d: check failed: %s\n", __FILE__, __LINE__, #cond); \
      ++failures;                                                     \
    }                                                                 \
  } while (0)

static bipedpbc_controller law; /* static storage, as firmware would hold it */

int main(void) {
  /* A state on the manifold at mid-step is not needed: any finite state gives finite torques. */
  const double q[5] = {0.45, 0.15, 0.3, 0.4, 0.05}, dq[5] = {0.2, -1.0, 0.1, 0.5, 0.8};
  const double bad_q[5] = {0.45, NAN, 0.3, 0.4, 0.05};
  bipedpbc_output out;
  CHECK(bipedpbc_controller_size() <= BIPEDPBC_CONTROLLER_BYTES);

  /* Storage no init() accepted. */
  memset(&law, 0, sizeof law);
  CHECK(bipedpbc_controller_compute(&law, q, dq, &out) == BIPEDPBC_NOT_INITIALIZED);
  CHECK(strcmp(bipedpbc_controller_name(&law), "") == 0);
  CHECK(bipedpbc_controller_compute(NULL, q, dq, &out) == BIPEDPBC_NOT_INITIALIZED);

  /* Every law from the exported tables. */
  const char* names[4] = {"ida-pbc", "pbc", "io-lin", "pd"};
  for (int k = 0; k < 4; ++k) {
    CHECK(bipedpbc_controller_init(&law, (bipedpbc_law)k, &rabbit_parameters, &rabbit_constraints,
                                   rabbit_gains[k][0], rabbit_gains[k][1]) == BIPEDPBC_OK);
    CHECK(strcmp(bipedpbc_controller_name(&law), names[k]) == 0);
    CHECK(bipedpbc_controller_compute(&law, q, dq, &out) == BIPEDPBC_OK);
    for (int i = 0; i < 4; ++i) CHECK(isfinite(out.u[i]) && fabs(out.u[i]) > 0.0);
    CHECK(bipedpbc_controller_compute(&law, bad_q, dq, &out) == BIPEDPBC_NOT_FINITE);
    CHECK(bipedpbc_controller_compute(&law, q, dq, NULL) == BIPEDPBC_INVALID_ARGUMENT);
  }

  /* Misuse of init: each refusal leaves the storage unusable. */
  const double* R = rabbit_gains[0][0];
  CHECK(bipedpbc_controller_init(NULL, BIPEDPBC_IDA_PBC, &rabbit_parameters, &rabbit_constraints, R, R) ==
        BIPEDPBC_INVALID_ARGUMENT);
  CHECK(bipedpbc_controller_init(&law, (bipedpbc_law)7, &rabbit_parameters, &rabbit_constraints, R, R) ==
        BIPEDPBC_INVALID_ARGUMENT);
  CHECK(bipedpbc_controller_compute(&law, q, dq, &out) == BIPEDPBC_NOT_INITIALIZED);
  double negative[16], asymmetric[16], nan_gain[16];
  memcpy(negative, R, sizeof negative);
  memcpy(asymmetric, R, sizeof asymmetric);
  memcpy(nan_gain, R, sizeof nan_gain);
  negative[5] = -1.0;
  asymmetric[1] = 3.0;
  nan_gain[0] = NAN;
  CHECK(bipedpbc_controller_init(&law, BIPEDPBC_IDA_PBC, &rabbit_parameters, &rabbit_constraints, R, negative) ==
        BIPEDPBC_NOT_POSITIVE_DEFINITE);
  CHECK(bipedpbc_controller_init(&law, BIPEDPBC_PBC, &rabbit_parameters, &rabbit_constraints, asymmetric, R) ==
        BIPEDPBC_INVALID_ARGUMENT);
  CHECK(bipedpbc_controller_init(&law, BIPEDPBC_PD, &rabbit_parameters, &rabbit_constraints, nan_gain, R) ==
        BIPEDPBC_NOT_FINITE);
  bipedpbc_parameters heavy = rabbit_parameters;
  heavy.torso.mass = -12.0;
  CHECK(bipedpbc_controller_init(&law, BIPEDPBC_IDA_PBC, &heavy, &rabbit_constraints, R, R) ==
        BIPEDPBC_INVALID_ARGUMENT);
  bipedpbc_parameters point_torso = rabbit_parameters; /* its CoM at the hip, no inertia: M singular */
  point_torso.torso.com = 0.0;
  point_torso.torso.inertia = 0.0;
  CHECK(bipedpbc_controller_init(&law, BIPEDPBC_IDA_PBC, &point_torso, &rabbit_constraints, R, R) ==
        BIPEDPBC_NOT_POSITIVE_DEFINITE);
  bipedpbc_constraints backward = rabbit_constraints;
  backward.theta_minus = backward.theta_plus - 0.1;
  CHECK(bipedpbc_controller_init(&law, BIPEDPBC_IDA_PBC, &rabbit_parameters, &backward, R, R) ==
        BIPEDPBC_INVALID_ARGUMENT);
  CHECK(bipedpbc_controller_compute(&law, q, dq, &out) == BIPEDPBC_NOT_INITIALIZED);
  CHECK(strcmp(bipedpbc_status_string(BIPEDPBC_NOT_POSITIVE_DEFINITE), "matrix not positive definite") == 0);

  /* Storage that is not 16-byte aligned (a packed struct, a byte offset): refused, never a crash. */
  static BIPEDPBC_ALIGNED(16) unsigned char pool[sizeof(bipedpbc_controller) + 16];
  const int offsets[4] = {1, 4, 8, 12};
  for (int k = 0; k < 4; ++k) {
    for (int j = 0; j < 4; ++j) {
      bipedpbc_controller* odd = (bipedpbc_controller*)(void*)(pool + offsets[j]);
      CHECK(bipedpbc_controller_init(odd, (bipedpbc_law)k, &rabbit_parameters, &rabbit_constraints,
                                     rabbit_gains[k][0], rabbit_gains[k][1]) == BIPEDPBC_INVALID_ARGUMENT);
      CHECK(bipedpbc_controller_compute(odd, q, dq, &out) == BIPEDPBC_INVALID_ARGUMENT);
      CHECK(strcmp(bipedpbc_controller_name(odd), "") == 0);
    }
  }

  /* OK means every output is finite: huge states and gains overflow the Lyapunov value first. */
  const double huge_q[5] = {1e155, -1e155, 1e155, 1e155, 1e155}, huge_dq[5] = {1e155, 1e155, -1e155, 1e155, 1e155};
  double huge_gain[2][16];
  int overflowed = 0;
  for (int k = 0; k < 4; ++k) {
    for (int i = 0; i < 16; ++i) {
      huge_gain[0][i] = rabbit_gains[k][0][i] * 1e300;
      huge_gain[1][i] = rabbit_gains[k][1][i] * 1e300;
    }
    for (int g = 0; g < 2; ++g) {
      const double* g1 = g ? huge_gain[0] : rabbit_gains[k][0];
      const double* g2 = g ? huge_gain[1] : rabbit_gains[k][1];
      CHECK(bipedpbc_controller_init(&law, (bipedpbc_law)k, &rabbit_parameters, &rabbit_constraints, g1, g2) ==
            BIPEDPBC_OK);
      for (int s = 0; s < 3; ++s) {
        const double* qs = s == 1 ? huge_q : q;
        const double* dqs = s == 2 ? huge_dq : dq;
        memset(&out, 0, sizeof out);
        const bipedpbc_status st = bipedpbc_controller_compute(&law, qs, dqs, &out);
        CHECK(st == BIPEDPBC_OK || st == BIPEDPBC_NOT_FINITE);
        const double* all = &out.u[0];
        int finite = 1;
        for (size_t i = 0; i < sizeof out / sizeof(double); ++i) finite &= isfinite(all[i]) != 0;
        CHECK(st != BIPEDPBC_OK || finite);
        overflowed += st == BIPEDPBC_NOT_FINITE;
      }
    }
  }
  CHECK(overflowed > 0); /* the cases above do reach the check */

  if (failures) fprintf(stderr, "%d check(s) failed\n", failures);
  else printf("C API: every check holds (storage %u of %d bytes)\n", (unsigned)bipedpbc_controller_size(),
              BIPEDPBC_CONTROLLER_BYTES);
  return failures != 0;
}
