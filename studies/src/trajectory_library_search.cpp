// The trajectory library's search: nearest cases, interpolation in normalized time, the guesses
// they give a scenario's problem, the warm start, and the warm-started sweep's schedule.

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>

#include "updraft/control/mpc.hpp"
#include "updraft/core/single_shooting.hpp"
#include "updraft/studies/trajectory_library.hpp"

namespace updraft::studies {

namespace {

double scaled_distance(const std::vector<double>& a, const std::vector<double>& b,
                       const std::vector<double>& scales) {
  double s = 0.0;
  for (std::size_t i = 0; i < a.size(); ++i) {
    const double d = (a[i] - b[i]) / scales[i];
    s += d * d;
  }
  return std::sqrt(s);
}

// Whether entry i of the decision vector is a Hermite rate (units per second).
std::vector<bool> rate_mask(const LibraryCase& c) {
  std::vector<bool> mask(static_cast<std::size_t>(c.decision.size()), false);
  int off = c.theta_offset;
  for (const LibraryControlChannel& ch : c.controls) {
    if (ch.kind == ControlKind::kConstant) {
      off += 1;
    } else if (ch.kind == ControlKind::kPiecewiseConstant) {
      off += ch.segments;
    } else {
      const int nodes = ch.periodic ? ch.segments : ch.segments + 1;
      for (int j = 0; j < nodes; ++j) mask[static_cast<std::size_t>(off + 2 * j + 1)] = true;
      off += 2 * nodes;
    }
  }
  return mask;
}

bool same_channels(const LibraryCase& c, const ControlParameterization& controls) {
  if (static_cast<int>(c.controls.size()) != controls.num_controls()) return false;
  for (int k = 0; k < controls.num_controls(); ++k) {
    const ControlChannelSpec& s = controls.channels()[k];
    const LibraryControlChannel& l = c.controls[k];
    if (s.kind != l.kind || s.segments != l.segments || s.periodic != l.periodic) return false;
  }
  return true;
}

}  // namespace

std::vector<Neighbour> nearest_cases(const TrajectoryLibrary& library,
                                     const std::vector<double>& query, int k) {
  if (k < 1) throw LibraryError(fmt::format("nearest cases: k must be >= 1, got {}", k));
  if (library.cases.empty()) {
    throw LibraryError(fmt::format("{}/index.json: cases: the library is empty", library.dir));
  }
  if (query.size() != library.parameter_names.size()) {
    throw LibraryError(
        fmt::format("nearest cases: the query has {} values, the library {} parameters",
                    query.size(), library.parameter_names.size()));
  }
  for (std::size_t i = 0; i < query.size(); ++i) {
    if (!std::isfinite(query[i])) {
      throw LibraryError(fmt::format("nearest cases: {} = {} is not finite",
                                     library.parameter_names[i], query[i]));
    }
  }
  std::vector<Neighbour> all;
  for (std::size_t i = 0; i < library.cases.size(); ++i) {
    all.push_back(
        {static_cast<int>(i), scaled_distance(query, library.cases[i].parameters, library.scales)});
  }
  // Equal distances (to kDistanceTieTolerance: the rounding of the scaled differences) keep the
  // library's case order.
  auto key = [](double d) { return std::round(d / kDistanceTieTolerance); };
  std::stable_sort(all.begin(), all.end(), [&key](const Neighbour& a, const Neighbour& b) {
    return key(a.distance) < key(b.distance);
  });
  all.resize(std::min(all.size(), static_cast<std::size_t>(k)));
  return all;
}

std::vector<double> interpolation_weights(const std::vector<Neighbour>& neighbours, double power) {
  std::vector<double> w(neighbours.size(), 0.0);
  for (std::size_t i = 0; i < neighbours.size(); ++i) {
    if (neighbours[i].distance <= kExactMatchDistance) {
      w[i] = 1.0;
      return w;
    }
  }
  double sum = 0.0;
  for (std::size_t i = 0; i < neighbours.size(); ++i) {
    w[i] = std::pow(neighbours[i].distance, -power);
    sum += w[i];
  }
  for (double& v : w) v /= sum;
  return w;
}

Vector resample(const Vector& from, const Vector& values, const Vector& to) {
  if (from.size() != values.size() || from.size() < 1) {
    throw LibraryError(
        fmt::format("resample: {} points and {} values", from.size(), values.size()));
  }
  Vector out(to.size());
  const int n = static_cast<int>(from.size());
  for (int i = 0; i < to.size(); ++i) {
    const double t = to[i];
    if (n == 1 || t <= from[0]) {
      out[i] = values[0];
    } else if (t >= from[n - 1]) {
      out[i] = values[n - 1];
    } else {
      const int k =
          static_cast<int>(std::upper_bound(from.data(), from.data() + n, t) - from.data()) - 1;
      const double s = (t - from[k]) / (from[k + 1] - from[k]);
      out[i] = (1.0 - s) * values[k] + s * values[k + 1];
    }
  }
  return out;
}

LibraryCase blend_cases(const std::vector<const LibraryCase*>& cases,
                        const std::vector<double>& weights) {
  if (cases.empty() || cases.size() != weights.size()) {
    throw LibraryError(fmt::format("blend: {} cases and {} weights", cases.size(), weights.size()));
  }
  const LibraryCase& first = *cases.front();
  LibraryCase b = first;
  b.id = "blend";
  b.file.clear();
  b.gain_m = 0.0;
  b.tf_s = 0.0;
  std::fill(b.parameters.begin(), b.parameters.end(), 0.0);
  b.decision.setZero();
  b.x0.setZero();
  b.p.setZero();
  b.states.setZero();
  b.control_values.setZero();
  const std::vector<bool> rate = rate_mask(first);
  for (std::size_t i = 0; i < cases.size(); ++i) b.tf_s += weights[i] * cases[i]->tf_s;
  for (std::size_t i = 0; i < cases.size(); ++i) {
    const LibraryCase& c = *cases[i];
    const double w = weights[i];
    if (c.decision.size() != first.decision.size() || c.x0.size() != first.x0.size() ||
        c.p.size() != first.p.size() || c.states.cols() != first.states.cols() ||
        c.control_values.cols() != first.control_values.cols() ||
        c.theta_offset != first.theta_offset) {
      throw LibraryError(
          fmt::format("blend: case {} has another transcription than {}", c.id, first.id));
    }
    for (std::size_t k = 0; k < b.parameters.size(); ++k) b.parameters[k] += w * c.parameters[k];
    b.gain_m += w * c.gain_m;
    for (int k = 0; k < b.decision.size(); ++k) {
      // Hermite rates (per second) blend as du/dtau = rate * tf, then back by the blended tf.
      b.decision[k] += rate[static_cast<std::size_t>(k)] ? w * c.decision[k] * c.tf_s / b.tf_s
                                                         : w * c.decision[k];
    }
    b.x0 += w * c.x0;
    b.p += w * c.p;
    for (int col = 0; col < b.states.cols(); ++col) {
      b.states.col(col) += w * resample(c.tau, c.states.col(col), first.tau);
    }
    for (int col = 0; col < b.control_values.cols(); ++col) {
      b.control_values.col(col) += w * resample(c.tau, c.control_values.col(col), first.tau);
    }
  }
  // The decision vector's tf entry: the blended tf exactly (it is a plain entry of the blend).
  return b;
}

Vector case_guess(const LibraryCase& c, const ScenarioProblem& problem) {
  const SingleShooting ss(problem.ocp, problem.controls, problem.steps);
  const ShootingLayout& layout = ss.layout();
  const OcpDimensions& dims = problem.ocp->dimensions();
  auto fail = [&c](const std::string& why) {
    return LibraryError(fmt::format("library case {}: {}", c.id.empty() ? "?" : c.id, why));
  };
  Vector v;
  if (c.decision_names == layout.names() && same_channels(c, problem.controls)) {
    v = c.decision;
  } else {
    if (c.x0.size() != dims.nx) {
      throw fail(fmt::format("has {} states, the problem {}", c.x0.size(), dims.nx));
    }
    if (c.p.size() != dims.np) {
      throw fail(fmt::format("has {} parameters, the problem {}", c.p.size(), dims.np));
    }
    if (static_cast<int>(c.controls.size()) != problem.controls.num_controls()) {
      throw fail(fmt::format("has {} controls, the problem {}", c.controls.size(),
                             problem.controls.num_controls()));
    }
    std::vector<ControlChannelSpec> specs;
    for (const LibraryControlChannel& ch : c.controls)
      specs.push_back({ch.kind, ch.segments, ch.periodic});
    const ControlParameterization source(specs, problem.controls.control_bounds(),
                                         problem.controls.rate_bounds());
    const Vector theta_src = c.decision.segment(c.theta_offset, c.num_theta);
    const double tf = c.tf_s;
    const int nu = problem.controls.num_controls();
    Vector u(nu), udot(nu);
    Vector theta = Vector::Zero(problem.controls.num_parameters());
    for (int ch = 0; ch < nu; ++ch) {
      const ControlChannelSpec& spec = problem.controls.channels()[ch];
      const int off = problem.controls.offset(ch);
      if (spec.kind == ControlKind::kConstant) {
        constexpr int kSamples = 256;
        double mean = 0.0;
        for (int j = 0; j < kSamples; ++j) {
          source.evaluate(theta_src, tf, (j + 0.5) / kSamples, -1.0, u);
          mean += u[ch] / kSamples;
        }
        theta[off] = mean;
      } else if (spec.kind == ControlKind::kPiecewiseConstant) {
        for (int j = 0; j < spec.segments; ++j) {
          source.evaluate(theta_src, tf, (j + 0.5) / spec.segments, -1.0, u);
          theta[off + j] = u[ch];
        }
      } else {
        const int nodes = spec.periodic ? spec.segments : spec.segments + 1;
        for (int j = 0; j < nodes; ++j) {
          const double tau = static_cast<double>(j) / spec.segments;
          source.evaluate(theta_src, tf, tau, -1.0, u);
          source.evaluate_rate(theta_src, tf, tau, udot);
          theta[off + 2 * j] = u[ch];
          theta[off + 2 * j + 1] = udot[ch];
        }
      }
    }
    v = layout.pack(c.x0, theta, c.p, tf);
  }
  const Bounds& b = layout.bounds();
  for (int i = 0; i < v.size(); ++i) v[i] = std::clamp(v[i], b.lower[i], b.upper[i]);
  return v;
}

std::vector<double> scenario_parameters(const TrajectoryLibrary& library,
                                        const Scenario& scenario) {
  const control::PlantModel plant{scenario.glider, scenario.wind};
  std::vector<double> q;
  for (const std::string& name : library.parameter_names) {
    try {
      q.push_back(control::plant_setting_value(plant, name));
    } catch (const std::invalid_argument& e) {
      std::string why = e.what();
      const std::string prefix = "--set " + name + ": ";
      if (why.rfind(prefix, 0) == 0) why = why.substr(prefix.size());
      throw LibraryError(
          fmt::format("{}/index.json: parameters: '{}' is not a key of scenario {} ({})",
                      library.dir, name, scenario.id, why));
    }
  }
  return q;
}

void LibraryWarmStartOptions::validate() const {
  if (neighbours < 1) {
    throw LibraryError(
        fmt::format("LibraryWarmStartOptions.neighbours must be >= 1, got {}", neighbours));
  }
  if (!(power > 0.0) || !std::isfinite(power)) {
    throw LibraryError(
        fmt::format("LibraryWarmStartOptions.power must be finite and > 0, got {}", power));
  }
}

int choose_candidate(const std::vector<CycleAnalysis>& candidates) {
  if (candidates.empty()) throw LibraryError("choose candidate: no candidates");
  auto ratio = [](const CycleAnalysis& a) {
    return std::isfinite(a.max_closure_ratio) ? a.max_closure_ratio : INFINITY;
  };
  bool any_feasible = false;
  double smallest = INFINITY;
  for (const CycleAnalysis& a : candidates) {
    any_feasible = any_feasible || a.feasible;
    smallest = std::min(smallest, ratio(a));
  }
  int best = -1;
  for (int i = 0; i < static_cast<int>(candidates.size()); ++i) {
    const CycleAnalysis& a = candidates[i];
    const bool eligible =
        any_feasible ? a.feasible
                     : std::isfinite(smallest) && ratio(a) <= kNearClosureFactor * smallest;
    if (!eligible) continue;
    if (best < 0 || a.altitude_gain_m > candidates[best].altitude_gain_m) best = i;
  }
  return best < 0 ? 0 : best;
}

std::vector<int> rank_candidates(const std::vector<CycleAnalysis>& candidates) {
  if (candidates.empty()) throw LibraryError("rank candidates: no candidates");
  std::vector<int> left(candidates.size());
  for (std::size_t i = 0; i < left.size(); ++i) left[i] = static_cast<int>(i);
  std::vector<int> ranking;
  while (!left.empty()) {
    std::vector<CycleAnalysis> rest;
    for (int i : left) rest.push_back(candidates[i]);
    const int pick = choose_candidate(rest);
    ranking.push_back(left[pick]);
    left.erase(left.begin() + pick);
  }
  return ranking;
}

LibraryWarmStart library_warm_start(const TrajectoryLibrary& library, const Scenario& scenario,
                                    const LibraryWarmStartOptions& options) {
  options.validate();
  if (library.cases.empty()) {
    throw LibraryError(fmt::format("{}/index.json: cases: the library is empty", library.dir));
  }
  LibraryWarmStart ws;
  ws.query = scenario_parameters(library, scenario);
  ws.neighbours = nearest_cases(library, ws.query, options.neighbours);
  ws.weights = interpolation_weights(ws.neighbours, options.power);
  const ScenarioProblem problem = build_problem(scenario);
  const auto* ocp = dynamic_cast<const ClosedCycleOcp*>(problem.ocp.get());
  if (ocp == nullptr) {
    throw LibraryError(fmt::format(
        "scenario {} is not a closed cycle: a library warm start needs one", scenario.id));
  }
  const SingleShooting ss(problem.ocp, problem.controls, problem.steps);
  const LibraryCase& nearest = library.cases[ws.neighbours.front().index];
  ws.resampled =
      !(nearest.decision_names == ss.layout().names() && same_channels(nearest, problem.controls));
  auto add = [&](const LibraryCase& c) {
    LibraryCandidate cand;
    cand.name = c.id;
    cand.guess = case_guess(c, problem);
    cand.analysis = analyze_cycle(*ocp, problem.controls, problem.steps, cand.guess);
    ws.candidates.push_back(std::move(cand));
  };
  std::vector<const LibraryCase*> blended;
  std::vector<double> w;
  for (std::size_t i = 0; i < ws.neighbours.size(); ++i) {
    if (ws.weights[i] > 0.0) {
      blended.push_back(&library.cases[ws.neighbours[i].index]);
      w.push_back(ws.weights[i]);
    }
  }
  if (blended.size() >= 2) add(blend_cases(blended, w));
  for (const Neighbour& n : ws.neighbours) add(library.cases[n.index]);
  std::vector<CycleAnalysis> analyses;
  for (const LibraryCandidate& c : ws.candidates) analyses.push_back(c.analysis);
  ws.chosen = choose_candidate(analyses);
  for (int i : rank_candidates(analyses)) {
    const Vector& g = ws.candidates[i].guess;
    const bool repeated = std::any_of(ws.ranking.begin(), ws.ranking.end(), [&](int j) {
      const Vector& h = ws.candidates[j].guess;
      return h.size() == g.size() && (h.array() == g.array()).all();
    });
    if (!repeated) ws.ranking.push_back(i);
  }
  return ws;
}

void WarmStartScheduleOptions::validate() const {
  if (cold_cases < 0) {
    throw LibraryError(
        fmt::format("WarmStartScheduleOptions.cold_cases must be >= 0, got {}", cold_cases));
  }
  if (wave_size < 0) {
    throw LibraryError(
        fmt::format("WarmStartScheduleOptions.wave_size must be >= 0, got {}", wave_size));
  }
  if (!(reach >= 1.0) || !std::isfinite(reach)) {
    throw LibraryError(
        fmt::format("WarmStartScheduleOptions.reach must be finite and >= 1, got {}", reach));
  }
}

WarmStartSchedule warm_start_schedule(const std::vector<std::vector<double>>& points,
                                      const std::vector<double>& scales,
                                      const WarmStartScheduleOptions& options) {
  options.validate();
  for (std::size_t k = 0; k < scales.size(); ++k) {
    if (!(scales[k] > 0.0) || !std::isfinite(scales[k])) {
      throw LibraryError(fmt::format(
          "warm-start schedule: scales[{}] must be finite and > 0, got {}", k, scales[k]));
    }
  }
  for (std::size_t i = 0; i < points.size(); ++i) {
    if (points[i].size() != scales.size()) {
      throw LibraryError(fmt::format("warm-start schedule: case {} has {} values, expected {}", i,
                                     points[i].size(), scales.size()));
    }
    for (double v : points[i]) {
      if (!std::isfinite(v))
        throw LibraryError(fmt::format("warm-start schedule: case {} has a non-finite value", i));
    }
  }
  WarmStartSchedule s;
  const int n = static_cast<int>(points.size());
  if (n == 0) return s;
  const int cold = std::min(n, options.cold_cases > 0 ? options.cold_cases : (n + 7) / 8);
  // nearest[i]: distance from case i to the nearest scheduled case (-1 once scheduled).
  std::vector<double> nearest(static_cast<std::size_t>(n), std::numeric_limits<double>::infinity());
  auto schedule = [&](int i) {
    nearest[i] = -1.0;
    for (int j = 0; j < n; ++j) {
      if (nearest[j] >= 0.0)
        nearest[j] = std::min(nearest[j], scaled_distance(points[i], points[j], scales));
    }
  };
  s.cold.push_back(0);
  schedule(0);
  while (static_cast<int>(s.cold.size()) < cold) {
    int far = -1;
    for (int j = 0; j < n; ++j) {
      if (nearest[j] >= 0.0 && (far < 0 || nearest[j] > nearest[far])) far = j;
    }
    s.cold.push_back(far);
    schedule(far);
  }
  int left = n - cold;
  while (left > 0) {
    double dmin = std::numeric_limits<double>::infinity();
    for (int j = 0; j < n; ++j) {
      if (nearest[j] >= 0.0) dmin = std::min(dmin, nearest[j]);
    }
    std::vector<int> wave;
    for (int j = 0; j < n; ++j) {
      if (nearest[j] >= 0.0 && nearest[j] <= options.reach * dmin * (1.0 + 1e-12))
        wave.push_back(j);
    }
    std::stable_sort(wave.begin(), wave.end(),
                     [&](int a, int b) { return nearest[a] < nearest[b]; });
    if (options.wave_size > 0 && static_cast<int>(wave.size()) > options.wave_size) {
      wave.resize(static_cast<std::size_t>(options.wave_size));
    }
    for (int j : wave) schedule(j);
    left -= static_cast<int>(wave.size());
    s.waves.push_back(std::move(wave));
  }
  return s;
}

}  // namespace updraft::studies
