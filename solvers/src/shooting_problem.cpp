#include "updraft/solvers/shooting_problem.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <stdexcept>

namespace updraft {

void ControlBoundPenalty::validate() const {
  auto fail = [](const char* field, const char* rule, double v) {
    std::ostringstream os;
    os << "ControlBoundPenalty." << field << " must be " << rule << ", got " << v;
    throw std::invalid_argument(os.str());
  };
  if (!(std::isfinite(weight) && weight >= 0.0)) fail("weight", "finite and >= 0", weight);
  if (!(std::isfinite(relative_scale) && relative_scale > 0.0))
    fail("relative_scale", "finite and > 0", relative_scale);
  if (!(std::isfinite(relative_margin) && relative_margin >= 0.0))
    fail("relative_margin", "finite and >= 0", relative_margin);
}

struct ShootingBoxProblem::Slot {
  SingleShooting::Workspace ws;
  Vector v;     // unscaled unknowns
  Vector grad;  // dJ/dv
  Vector x0, theta, p;
};

// Returns the slot to the pool on destruction (also when an evaluation throws).
class ShootingBoxProblem::Lease {
 public:
  explicit Lease(const ShootingBoxProblem& owner) : owner_(owner), slot_(owner.acquire()) {}
  ~Lease() { owner_.release(slot_); }
  Lease(const Lease&) = delete;
  Lease& operator=(const Lease&) = delete;
  Slot& operator*() const { return *slot_; }

 private:
  const ShootingBoxProblem& owner_;
  Slot* slot_;
};

ShootingBoxProblem::ShootingBoxProblem(std::shared_ptr<const SingleShooting> shooting,
                                       VariableScaling scaling,
                                       ControlBoundPenalty control_penalty)
    : shooting_(std::move(shooting)), scaling_(scaling), control_penalty_(control_penalty) {
  init();
}

ShootingBoxProblem::ShootingBoxProblem(std::shared_ptr<const Ocp> ocp,
                                       const PenaltyWeights& weights,
                                       ControlParameterization controls, int steps,
                                       VariableScaling scaling,
                                       ControlBoundPenalty control_penalty)
    : shooting_(std::make_shared<SingleShooting>(
          std::make_shared<PenaltyOcp>(std::move(ocp), weights), std::move(controls), steps)),
      scaling_(scaling),
      control_penalty_(control_penalty) {
  init();
}

ShootingBoxProblem::~ShootingBoxProblem() = default;

void ShootingBoxProblem::init() {
  if (!shooting_) throw std::invalid_argument("ShootingBoxProblem: null SingleShooting");
  control_penalty_.validate();
  if (control_penalty_.weight > 0.0)
    control_rows_ = ControlBoundConstraints(shooting_->controls(), shooting_->steps());
  const int nr = control_rows_.size();
  row_lower_.resize(nr);
  row_upper_.resize(nr);
  row_scale_.resize(nr);
  for (int r = 0; r < nr; ++r) {
    const double lo = control_rows_.bounds().lower(r), hi = control_rows_.bounds().upper(r);
    const double magnitude = std::max(1.0, std::isfinite(hi) ? std::abs(hi) : std::abs(lo));
    row_lower_(r) = lo + control_penalty_.relative_margin * magnitude;
    row_upper_(r) = hi - control_penalty_.relative_margin * magnitude;
    row_scale_(r) = control_penalty_.relative_scale * magnitude;
  }
  const Bounds& b = shooting_->variable_bounds();
  const int n = b.size();
  offset_ = Vector::Zero(n);
  width_ = Vector::Ones(n);
  bounds_ = b;
  if (scaling_ == VariableScaling::kUnitBox) {
    for (int i = 0; i < n; ++i) {
      const double w = b.upper[i] - b.lower[i];
      if (std::isfinite(w) && w > 0.0) {
        offset_[i] = b.lower[i];
        width_[i] = w;
        bounds_.lower[i] = 0.0;
        bounds_.upper[i] = 1.0;
      }
    }
  }
}

ShootingBoxProblem::Slot* ShootingBoxProblem::acquire() const {
  {
    std::lock_guard lock(mutex_);
    if (!free_.empty()) {
      Slot* s = free_.back();
      free_.pop_back();
      return s;
    }
  }
  auto slot = std::make_unique<Slot>();
  slot->ws = shooting_->make_workspace();
  slot->v.resize(shooting_->num_variables());
  slot->grad.resize(shooting_->num_variables());
  slot->x0.resize(shooting_->ocp().dimensions().nx);
  slot->theta.resize(shooting_->layout().num_theta());
  slot->p.resize(shooting_->ocp().dimensions().np);
  std::lock_guard lock(mutex_);
  all_.push_back(std::move(slot));
  free_.reserve(all_.size());
  return all_.back().get();
}

void ShootingBoxProblem::release(Slot* slot) const {
  std::lock_guard lock(mutex_);
  free_.push_back(slot);  // capacity reserved in acquire(): no allocation
}

int ShootingBoxProblem::workspaces_created() const {
  std::lock_guard lock(mutex_);
  return static_cast<int>(all_.size());
}

double ShootingBoxProblem::control_bound_penalty(const ConstVectorRef& v, Vector* grad) const {
  if (control_rows_.size() == 0) return 0.0;
  const ShootingLayout& layout = shooting_->layout();
  Vector x0(shooting_->ocp().dimensions().nx), theta(layout.num_theta()),
      p(shooting_->ocp().dimensions().np);
  double tf = 0.0;
  layout.unpack(v, x0, theta, p, tf);
  return penalty_at(theta, tf, grad);
}

double ShootingBoxProblem::penalty_at(const Vector& theta, double tf, Vector* grad) const {
  const ShootingLayout& layout = shooting_->layout();
  const double w = control_penalty_.weight;
  double total = 0.0;
  ControlBoundConstraints::RowDerivatives d;
  for (int r = 0; r < control_rows_.size(); ++r) {
    control_rows_.derivatives(r, theta, tf, false, d);
    const double e =
        d.value > row_upper_(r) ? d.value - row_upper_(r)
                                : (d.value < row_lower_(r) ? d.value - row_lower_(r) : 0.0);
    if (e == 0.0) continue;
    const double scale = row_scale_(r);
    total += w * (e / scale) * (e / scale);
    if (grad == nullptr) continue;
    const double de = 2.0 * w * e / (scale * scale);
    const auto& row = control_rows_.rows()[r];
    for (int i = 0; i < row.num_theta; ++i)
      (*grad)(layout.theta_offset() + row.theta[i]) += de * d.gradient[i];
    if (layout.tf_free()) (*grad)(layout.tf_index()) += de * d.gradient[row.num_theta];
  }
  return total;
}

double ShootingBoxProblem::value(const ConstVectorRef& y) const {
  Lease lease(*this);
  Slot& s = *lease;
  s.v = offset_ + width_.cwiseProduct(y);
  const double value = shooting_->objective(s.v, s.ws);
  if (control_rows_.size() == 0) return value;
  shooting_->layout().unpack(s.v, s.x0, s.theta, s.p, s.ws.tf);
  return value + penalty_at(s.theta, s.ws.tf, nullptr);
}

double ShootingBoxProblem::value_and_gradient(const ConstVectorRef& y, VectorRef g) const {
  Lease lease(*this);
  Slot& s = *lease;
  s.v = offset_ + width_.cwiseProduct(y);
  double value = shooting_->objective_gradient(s.v, s.grad, s.ws);
  if (control_rows_.size() > 0) {
    shooting_->layout().unpack(s.v, s.x0, s.theta, s.p, s.ws.tf);
    value += penalty_at(s.theta, s.ws.tf, &s.grad);
  }
  g = s.grad.cwiseProduct(width_);
  return value;
}

std::string ShootingBoxProblem::variable_name(int i) const {
  const auto& names = shooting_->layout().names();
  if (i >= 0 && i < static_cast<int>(names.size())) return names[i];
  return BoxProblem::variable_name(i);
}

Vector ShootingBoxProblem::to_shooting(const ConstVectorRef& y) const {
  if (scaling_ == VariableScaling::kNone) return y;
  return offset_ + width_.cwiseProduct(y);
}

Vector ShootingBoxProblem::from_shooting(const ConstVectorRef& v) const {
  if (scaling_ == VariableScaling::kNone) return v;
  return (v - offset_).cwiseQuotient(width_);
}

}  // namespace updraft
