// The C API (bipedpbc/control.h) on the laws of laws.hpp: a tag and the law, constructed in the
// caller's storage by placement new (no heap).
#include "bipedpbc/control.h"

#include <cmath>
#include <cstdint>
#include <new>

#include "bipedpbc/laws.hpp"

namespace {

using namespace bipedpbc;

constexpr std::uint32_t kReady = 0x42504243u;  // "BPBC": set by a successful init

struct Slot {
  std::uint32_t ready;
  bipedpbc_law law;
  alignas(16) unsigned char object[sizeof(control::IdaPbc) > sizeof(control::IoLinearization)
                                       ? sizeof(control::IdaPbc) : sizeof(control::IoLinearization)];
};
static_assert(sizeof(control::PassivityHzd) <= sizeof(Slot::object) && sizeof(control::OutputPd) <= sizeof(Slot::object));
static_assert(sizeof(Slot) <= BIPEDPBC_CONTROLLER_BYTES, "raise BIPEDPBC_CONTROLLER_BYTES");
static_assert(alignof(Slot) <= 16 && alignof(control::IdaPbc) <= 16);
static_assert(static_cast<int>(Status::kNotInitialized) == BIPEDPBC_NOT_INITIALIZED);

// The storage must be as aligned as the laws' Eigen members (the struct's alignas gives that; a
// packed struct or a byte offset does not): vectorized stores into misaligned storage would fault.
bool aligned(const void* storage) noexcept {
  return reinterpret_cast<std::uintptr_t>(storage) % alignof(Slot) == 0;
}

Slot* slot(bipedpbc_controller* s) noexcept { return reinterpret_cast<Slot*>(s->bytes); }
const Slot* slot(const bipedpbc_controller* s) noexcept { return reinterpret_cast<const Slot*>(s->bytes); }

const control::Law* law_of(const bipedpbc_controller* storage) noexcept {
  if (!storage || !aligned(storage) || slot(storage)->ready != kReady) return nullptr;
  const Slot* s = slot(storage);
  switch (s->law) {
    case BIPEDPBC_IDA_PBC: return std::launder(reinterpret_cast<const control::IdaPbc*>(s->object));
    case BIPEDPBC_PBC: return std::launder(reinterpret_cast<const control::PassivityHzd*>(s->object));
    case BIPEDPBC_IO_LIN: return std::launder(reinterpret_cast<const control::IoLinearization*>(s->object));
    case BIPEDPBC_PD: return std::launder(reinterpret_cast<const control::OutputPd*>(s->object));
  }
  return nullptr;
}

Link link(const bipedpbc_link& l) noexcept { return Link{l.mass, l.length, l.com, l.inertia}; }

template <class L>
Status make(Slot* s, const Model& model, const VirtualConstraints& c, const MatU& g1, const MatU& g2) noexcept {
  L* law = new (s->object) L();
  return law->init(model, c, g1, g2);
}

void copy4(const VecU& v, double* out) noexcept {
  for (int i = 0; i < kActuated; ++i) out[i] = v[i];
}

// Every number compute() returns OK for is finite (huge states or gains can overflow the
// Lyapunov value while the torques stay finite).
bool finite(const ControlOutput& o) noexcept {
  return o.u.allFinite() && o.y.allFinite() && o.dy.allFinite() && std::isfinite(o.lyapunov) &&
         std::isfinite(o.lyapunov_rate) && o.q_tilde.allFinite() && o.p_tilde.allFinite() && o.w2.allFinite() &&
         o.v_c.allFinite() && o.v_t.allFinite();
}

}  // namespace

extern "C" {

bipedpbc_status bipedpbc_controller_init(bipedpbc_controller* storage, bipedpbc_law law,
                                         const bipedpbc_parameters* p, const bipedpbc_constraints* c,
                                         const double gain1[16], const double gain2[16]) {
  if (!storage || !aligned(storage) || !p || !c || !gain1 || !gain2) return BIPEDPBC_INVALID_ARGUMENT;
  Slot* s = slot(storage);
  s->ready = 0;
  Parameters parameters;
  parameters.torso = link(p->torso);
  parameters.femur = link(p->femur);
  parameters.tibia = link(p->tibia);
  parameters.gravity = p->gravity;
  parameters.rotor_inertia = p->rotor_inertia;
  parameters.gear_ratio = p->gear_ratio;
  Model model;
  if (const Status st = model.init(parameters); st != Status::kOk) return static_cast<bipedpbc_status>(st);
  VirtualConstraints constraints;
  for (int r = 0; r < kActuated; ++r)
    for (int k = 0; k <= kBezierDegree; ++k) constraints.alpha(r, k) = c->alpha[r][k];
  constraints.theta_plus = c->theta_plus;
  constraints.theta_minus = c->theta_minus;
  const MatU g1 = Eigen::Map<const Eigen::Matrix<double, kActuated, kActuated, Eigen::RowMajor>>(gain1);
  const MatU g2 = Eigen::Map<const Eigen::Matrix<double, kActuated, kActuated, Eigen::RowMajor>>(gain2);
  Status st = Status::kInvalidArgument;
  switch (law) {
    case BIPEDPBC_IDA_PBC: st = make<control::IdaPbc>(s, model, constraints, g1, g2); break;
    case BIPEDPBC_PBC: st = make<control::PassivityHzd>(s, model, constraints, g1, g2); break;
    case BIPEDPBC_IO_LIN: st = make<control::IoLinearization>(s, model, constraints, g1, g2); break;
    case BIPEDPBC_PD: st = make<control::OutputPd>(s, model, constraints, g1, g2); break;
  }
  if (st == Status::kOk) {
    s->law = law;
    s->ready = kReady;
  }
  return static_cast<bipedpbc_status>(st);
}

bipedpbc_status bipedpbc_controller_compute(const bipedpbc_controller* storage, const double q[5], const double dq[5],
                                            bipedpbc_output* out) {
  if (storage && !aligned(storage)) return BIPEDPBC_INVALID_ARGUMENT;
  const control::Law* law = law_of(storage);
  if (!law) return BIPEDPBC_NOT_INITIALIZED;
  if (!q || !dq || !out) return BIPEDPBC_INVALID_ARGUMENT;
  ControlOutput o;
  const Status st = law->compute(Eigen::Map<const VecQ>(q), Eigen::Map<const VecQ>(dq), o);
  if (st != Status::kOk) return static_cast<bipedpbc_status>(st);
  if (!finite(o)) return BIPEDPBC_NOT_FINITE;
  copy4(o.u, out->u);
  copy4(o.y, out->y);
  copy4(o.dy, out->dy);
  out->lyapunov = o.lyapunov;
  out->lyapunov_rate = o.lyapunov_rate;
  copy4(o.q_tilde, out->q_tilde);
  copy4(o.p_tilde, out->p_tilde);
  copy4(o.w2, out->w2);
  copy4(o.v_c, out->v_c);
  copy4(o.v_t, out->v_t);
  return BIPEDPBC_OK;
}

const char* bipedpbc_controller_name(const bipedpbc_controller* storage) {
  const control::Law* law = law_of(storage);
  return law ? law->name() : "";
}

size_t bipedpbc_controller_size(void) { return sizeof(Slot); }

const char* bipedpbc_status_string(bipedpbc_status status) { return to_string(static_cast<Status>(status)); }

}  // extern "C"
