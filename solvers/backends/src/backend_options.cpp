#include "updraft/solvers/backend_options.hpp"

#include <cerrno>
#include <climits>
#include <cmath>
#include <cstdlib>
#include <functional>
#include <stdexcept>

#include "updraft/solvers/ipopt_solver.hpp"
#include "updraft/solvers/nlopt_solver.hpp"
#include "updraft/sqp/sparse_sqp.hpp"

namespace updraft::backends {

namespace {

enum class Kind { kNumber, kInteger, kBool, kString, kUnsigned };

// One field of a backend's Options: the option's name, its type and where it goes.
template <class Options>
struct Field {
  const char* name;
  const char* field;  // the Options member, as its validate() names it
  Kind kind;
  std::function<void(Options&, const std::string&)> set;
};

template <class Options>
Field<Options> number(const char* name, const char* field, double Options::*member) {
  return {name, field, Kind::kNumber, [member](Options& o, const std::string& v) {
            o.*member = std::strtod(v.c_str(), nullptr);
          }};
}

template <class Options>
Field<Options> integer(const char* name, const char* field, int Options::*member) {
  return {name, field, Kind::kInteger, [member](Options& o, const std::string& v) {
            o.*member = static_cast<int>(std::strtol(v.c_str(), nullptr, 10));
          }};
}

const std::vector<Field<NloptOptions>>& nlopt_fields() {
  static const std::vector<Field<NloptOptions>> fields = {
      number("ftol_rel", "relative_tolerance", &NloptOptions::relative_tolerance),
      number("ftol_abs", "absolute_tolerance", &NloptOptions::absolute_tolerance),
      number("xtol_rel", "x_relative_tolerance", &NloptOptions::x_relative_tolerance),
      number("constraint_tol", "constraint_tolerance", &NloptOptions::constraint_tolerance),
      integer("maxeval", "max_evaluations", &NloptOptions::max_evaluations),
      integer("population", "population", &NloptOptions::population),
      integer("local_maxeval", "local_max_evaluations", &NloptOptions::local_max_evaluations),
      {"seed", "seed", Kind::kUnsigned,
       [](NloptOptions& o, const std::string& v) {
         o.seed = std::strtoull(v.c_str(), nullptr, 10);
       }},
      {"local_algorithm", "local_algorithm", Kind::kString,
       [](NloptOptions& o, const std::string& v) { o.local_algorithm = v; }},
  };
  return fields;
}

using sqp::SparseSqpOptions;

const std::vector<Field<SparseSqpOptions>>& sqp_fields() {
#define UPDRAFT_SQP_NUMBER(f) number(#f, #f, &SparseSqpOptions::f)
#define UPDRAFT_SQP_INTEGER(f) integer(#f, #f, &SparseSqpOptions::f)
  static const std::vector<Field<SparseSqpOptions>> fields = {
      UPDRAFT_SQP_NUMBER(tolerance),
      UPDRAFT_SQP_NUMBER(constraint_tolerance),
      UPDRAFT_SQP_NUMBER(acceptable_tolerance),
      UPDRAFT_SQP_INTEGER(acceptable_iterations),
      UPDRAFT_SQP_INTEGER(max_iterations),
      UPDRAFT_SQP_INTEGER(stall_iterations),
      UPDRAFT_SQP_NUMBER(initial_barrier),
      UPDRAFT_SQP_NUMBER(barrier_decrease),
      UPDRAFT_SQP_NUMBER(bound_push),
      UPDRAFT_SQP_NUMBER(bound_relax),
      UPDRAFT_SQP_NUMBER(warm_start_barrier),
      UPDRAFT_SQP_NUMBER(warm_start_bound_push),
      UPDRAFT_SQP_INTEGER(warm_start_max_iterations),
      UPDRAFT_SQP_NUMBER(armijo),
      UPDRAFT_SQP_INTEGER(max_backtracks),
      {"second_order_correction", "second_order_correction", Kind::kBool,
       [](SparseSqpOptions& o, const std::string& v) { o.second_order_correction = v == "true"; }},
      UPDRAFT_SQP_INTEGER(max_restoration_iterations),
      UPDRAFT_SQP_NUMBER(soft_restoration_reduction),
      UPDRAFT_SQP_INTEGER(max_soft_restoration_steps),
      UPDRAFT_SQP_INTEGER(watchdog_trigger),
      UPDRAFT_SQP_INTEGER(watchdog_trial_iterations),
      UPDRAFT_SQP_INTEGER(degenerate_hessian_iterations),
  };
#undef UPDRAFT_SQP_NUMBER
#undef UPDRAFT_SQP_INTEGER
  return fields;
}

// Whether `text` is a value of `kind` (numbers finite, integers in int's range).
bool well_formed(Kind kind, const std::string& text) {
  if (text.empty()) return false;
  char* end = nullptr;
  errno = 0;
  switch (kind) {
    case Kind::kNumber: {
      const double v = std::strtod(text.c_str(), &end);
      return end == text.c_str() + text.size() && errno == 0 && std::isfinite(v);
    }
    case Kind::kInteger: {
      const long v = std::strtol(text.c_str(), &end, 10);
      return end == text.c_str() + text.size() && errno == 0 && v >= INT_MIN && v <= INT_MAX;
    }
    case Kind::kUnsigned:
      if (text[0] == '-' || text[0] == '+') return false;
      std::strtoull(text.c_str(), &end, 10);
      return end == text.c_str() + text.size() && errno == 0;
    case Kind::kBool:
      return text == "true" || text == "false";
    case Kind::kString:
      return true;
  }
  return false;
}

const char* kind_name(Kind kind) {
  switch (kind) {
    case Kind::kNumber:
      return "a finite number";
    case Kind::kInteger:
      return "an integer";
    case Kind::kUnsigned:
      return "an integer >= 0";
    case Kind::kBool:
      return "true or false";
    case Kind::kString:
      return "a name";
  }
  return "";
}

template <class Options>
const Field<Options>& find_field(const std::vector<Field<Options>>& fields,
                                 const BackendOption& o) {
  for (const auto& f : fields) {
    if (o.name == f.name) {
      if (!well_formed(f.kind, o.value)) {
        throw std::invalid_argument(o.backend + " option " + o.name + ": bad value '" + o.value +
                                    "' (expected " + kind_name(f.kind) + ")");
      }
      return f;
    }
  }
  throw std::invalid_argument("unknown " + o.backend + " option '" + o.name +
                              "' (expected one of " +
                              [&] {
                                std::string s;
                                for (const auto& f : fields)
                                  s += (s.empty() ? "" : ", ") + std::string(f.name);
                                return s;
                              }() +
                              ")");
}

// Sets every option of `backend` on `options`, then validates them together; a failure names the
// option whose field the validator names (else every option given).
template <class Options>
void apply_all(Options& options, const std::vector<Field<Options>>& fields,
               const std::string& backend, const std::vector<BackendOption>& given) {
  std::vector<const BackendOption*> mine;
  for (const auto& o : given) {
    if (o.backend != backend) continue;
    find_field(fields, o).set(options, o.value);
    mine.push_back(&o);
  }
  if (mine.empty()) return;
  try {
    options.validate();
  } catch (const std::invalid_argument& e) {
    const std::string what = e.what();
    std::string culprit;
    for (auto it = mine.rbegin(); it != mine.rend() && culprit.empty(); ++it) {
      const auto& f = find_field(fields, **it);
      if (what.find(std::string(".") + f.field + " ") != std::string::npos)
        culprit = (*it)->name + "=" + (*it)->value;
    }
    if (culprit.empty()) {
      for (const auto* o : mine)
        culprit += (culprit.empty() ? "" : ", ") + o->name + "=" + o->value;
    }
    throw std::invalid_argument(backend + " option " + culprit + ": bad value (" + what + ")");
  }
}

}  // namespace

std::vector<std::string> option_backends() { return {"ipopt", "nlopt", "sqp"}; }

std::vector<std::string> backend_option_names(const std::string& backend) {
  std::vector<std::string> names;
  if (backend == "nlopt") {
    for (const auto& f : nlopt_fields()) names.push_back(f.name);
  } else if (backend == "sqp") {
    for (const auto& f : sqp_fields()) names.push_back(f.name);
  }
  return names;
}

BackendOption parse_backend_option(const std::string& text) {
  const auto dot = text.find('.');
  const auto eq = text.find('=');
  if (dot == std::string::npos || eq == std::string::npos || dot == 0 || dot > eq ||
      eq == dot + 1) {
    throw std::invalid_argument("option '" + text + "' is not BACKEND.NAME=VALUE");
  }
  BackendOption o{text.substr(0, dot), text.substr(dot + 1, eq - dot - 1), text.substr(eq + 1)};
  if (o.backend == "ipopt") {
    IpoptOptions probe;
    set_ipopt_option(probe, o.name, o.value);
  } else if (o.backend == "nlopt") {
    NloptOptions probe;
    apply_all(probe, nlopt_fields(), "nlopt", {o});
  } else if (o.backend == "sqp") {
    find_field(sqp_fields(), o);  // the type; the range with the other options (apply)
  } else {
    throw std::invalid_argument("unknown backend '" + o.backend + "' in option '" + text +
                                "' (expected ipopt, nlopt, sqp)");
  }
  return o;
}

std::vector<BackendOption> parse_backend_options(const std::vector<std::string>& texts) {
  std::vector<BackendOption> options;
  for (const auto& t : texts) options.push_back(parse_backend_option(t));
  // The options of each backend together (sqp.tolerance against sqp.acceptable_tolerance, ...).
  IpoptSolver ipopt;
  NloptSolver nlopt;
  sqp::SparseSqpSolver sparse_sqp;
  apply_backend_options(ipopt, options);
  apply_backend_options(nlopt, options);
  apply_backend_options(sparse_sqp, options);
  return options;
}

void apply_backend_options(NlpSolver& solver, const std::vector<BackendOption>& options) {
  if (auto* ipopt = dynamic_cast<IpoptSolver*>(&solver)) {
    for (const auto& o : options)
      if (o.backend == "ipopt") set_ipopt_option(ipopt->mutable_options(), o.name, o.value);
  } else if (auto* nlopt = dynamic_cast<NloptSolver*>(&solver)) {
    apply_all(nlopt->mutable_options(), nlopt_fields(), "nlopt", options);
  } else if (auto* sparse_sqp = dynamic_cast<sqp::SparseSqpSolver*>(&solver)) {
    apply_all(sparse_sqp->mutable_options(), sqp_fields(), "sqp", options);
  }
}

}  // namespace updraft::backends
