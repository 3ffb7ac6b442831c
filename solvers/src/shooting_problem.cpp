#include "updraft/solvers/shooting_problem.hpp"

#include <cmath>
#include <stdexcept>

namespace updraft {

struct ShootingBoxProblem::Slot {
  SingleShooting::Workspace ws;
  Vector v;     // unscaled unknowns
  Vector grad;  // dJ/dv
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
                                       VariableScaling scaling)
    : shooting_(std::move(shooting)), scaling_(scaling) {
  init();
}

ShootingBoxProblem::ShootingBoxProblem(std::shared_ptr<const Ocp> ocp,
                                       const PenaltyWeights& weights,
                                       ControlParameterization controls, int steps,
                                       VariableScaling scaling)
    : shooting_(std::make_shared<SingleShooting>(
          std::make_shared<PenaltyOcp>(std::move(ocp), weights), std::move(controls), steps)),
      scaling_(scaling) {
  init();
}

ShootingBoxProblem::~ShootingBoxProblem() = default;

void ShootingBoxProblem::init() {
  if (!shooting_) throw std::invalid_argument("ShootingBoxProblem: null SingleShooting");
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

double ShootingBoxProblem::value(const ConstVectorRef& y) const {
  Lease lease(*this);
  Slot& s = *lease;
  if (scaling_ == VariableScaling::kNone) return shooting_->objective(y, s.ws);
  s.v = offset_ + width_.cwiseProduct(y);
  return shooting_->objective(s.v, s.ws);
}

double ShootingBoxProblem::value_and_gradient(const ConstVectorRef& y, VectorRef g) const {
  Lease lease(*this);
  Slot& s = *lease;
  if (scaling_ == VariableScaling::kNone) return shooting_->objective_gradient(y, g, s.ws);
  s.v = offset_ + width_.cwiseProduct(y);
  const double value = shooting_->objective_gradient(s.v, s.grad, s.ws);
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
