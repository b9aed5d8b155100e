/* The C API of the embedded core (bipedpbc::control): a control law in caller-provided storage,
 * for C firmware and for tools that speak only C. No heap, no exceptions; every function
 * returns a status or a value, never aborts. Arrays are row-major; q = (q1, ..., q5) in the
 * library's convention (docs/conventions.md), torques u = (u1, ..., u4) in N m.
 *
 *   bipedpbc_controller law;                                  // static storage, e.g.
 *   bipedpbc_controller_init(&law, BIPEDPBC_IDA_PBC, &params, &gait, R1, R2);
 *   bipedpbc_controller_compute(&law, q, dq, &out);           // each control instant
 *
 * The tables params, gait and the default gains come from `bipedpbc export-gait --format c`. */
#ifndef BIPEDPBC_CONTROL_H
#define BIPEDPBC_CONTROL_H

#include <stddef.h>

#ifdef __cplusplus
extern "C" {
#define BIPEDPBC_ALIGNED(n) alignas(n)
#else
#define BIPEDPBC_ALIGNED(n) _Alignas(n)
#endif

/* The values of bipedpbc::Status (status.hpp). */
typedef enum bipedpbc_status {
  BIPEDPBC_OK = 0,
  BIPEDPBC_NOT_POSITIVE_DEFINITE = 1,
  BIPEDPBC_NOT_FINITE = 2,
  BIPEDPBC_SOLVER_FAILURE = 3,
  BIPEDPBC_USER_LAW_FAILED = 4,
  BIPEDPBC_INVALID_ARGUMENT = 5,
  BIPEDPBC_NOT_INITIALIZED = 6
} bipedpbc_status;

/* The laws, as the registry names them: "ida-pbc", "pbc", "io-lin", "pd". */
typedef enum bipedpbc_law {
  BIPEDPBC_IDA_PBC = 0, /* gains R1, R2 */
  BIPEDPBC_PBC = 1,     /* gains Kp, Kd: the passivity-based HZD law of [6] */
  BIPEDPBC_IO_LIN = 2,  /* gains Kp, Kd */
  BIPEDPBC_PD = 3       /* gains Kp, Kd */
} bipedpbc_law;

/* One link: mass (kg), length (m), com (m from its proximal joint), inertia (kg m^2 about the CoM). */
typedef struct bipedpbc_link {
  double mass, length, com, inertia;
} bipedpbc_link;

/* The robot (bipedpbc::Parameters). */
typedef struct bipedpbc_parameters {
  bipedpbc_link torso, femur, tibia;
  double gravity, rotor_inertia, gear_ratio;
} bipedpbc_parameters;

/* The virtual constraints: alpha[joint][k], k = 0..6 Bezier coefficients; theta+ < theta-. */
typedef struct bipedpbc_constraints {
  double alpha[4][7];
  double theta_plus, theta_minus;
} bipedpbc_constraints;

/* One control step's torques and diagnostics (bipedpbc::ControlOutput). */
typedef struct bipedpbc_output {
  double u[4], y[4], dy[4];
  double lyapunov, lyapunov_rate;
  double q_tilde[4], p_tilde[4], w2[4], v_c[4], v_t[4]; /* IDA-PBC only (zero otherwise) */
} bipedpbc_output;

/* Storage for one law; its content is private. Do not copy it: init another one. It must be
 * 16-byte aligned, as this type is by itself: a bipedpbc_controller inside a packed struct, or
 * storage cast from a byte offset, is refused (INVALID_ARGUMENT from init and compute, "" from name). */
#define BIPEDPBC_CONTROLLER_BYTES 4096
typedef struct bipedpbc_controller {
  BIPEDPBC_ALIGNED(16) unsigned char bytes[BIPEDPBC_CONTROLLER_BYTES];
} bipedpbc_controller;

/* Sets up `law` in `storage`: gains are 4 x 4 row-major, SPD (R1, R2 or Kp, Kd). INVALID_ARGUMENT
 * for a null pointer, storage that is not 16-byte aligned, an unknown law, invalid parameters or constraints, or a non-symmetric gain;
 * NOT_FINITE or NOT_POSITIVE_DEFINITE for a bad gain, NOT_POSITIVE_DEFINITE for a robot whose mass
 * matrix is singular. On failure the storage is not usable. */
bipedpbc_status bipedpbc_controller_init(bipedpbc_controller* storage, bipedpbc_law law,
                                         const bipedpbc_parameters* parameters,
                                         const bipedpbc_constraints* constraints, const double gain1[16],
                                         const double gain2[16]);

/* The torques at the state (q, dq); NOT_INITIALIZED for storage that no init() accepted,
 * INVALID_ARGUMENT for misaligned storage or a null pointer, NOT_FINITE when the state is not
 * finite or any output would not be (out is then left as it was): OK means every field is finite. */
bipedpbc_status bipedpbc_controller_compute(const bipedpbc_controller* storage, const double q[5],
                                            const double dq[5], bipedpbc_output* out);

/* The law's registry name ("ida-pbc", ...), or "" for storage that no init() accepted. */
const char* bipedpbc_controller_name(const bipedpbc_controller* storage);

/* The bytes a law really uses (<= BIPEDPBC_CONTROLLER_BYTES). */
size_t bipedpbc_controller_size(void);

/* A short English description of a status. */
const char* bipedpbc_status_string(bipedpbc_status status);

#ifdef __cplusplus
}
#endif
#endif /* BIPEDPBC_CONTROL_H */
