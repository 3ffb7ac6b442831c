// Collocation scaling (core/collocation_scaling.hpp): the automatic rule from the bounds, the
// overrides by name, and the refusal of bad overrides.

#include "updraft/core/collocation_scaling.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <stdexcept>

#include "core/test_models.hpp"
#include "updraft/core/autodiff_ocp.hpp"
#include "updraft/core/collocation.hpp"

namespace updraft {
namespace {

using testing::CoupledModel;

// The coupled test model with bounds of several magnitudes.
std::shared_ptr<const Ocp> scaled_model() {
  OcpInfo info = testing::coupled_info(true);
  const double inf = std::numeric_limits<double>::infinity();
  info.state_bounds.lower(0) = -1000.0;                                            // a: [-1000, 10]
  info.state_bounds.upper(0) = 10.0;                                               // -> 1/1024
  info.initial_state_bounds.lower(2) = info.initial_state_bounds.upper(2) = 0.05;  // c -> 16
  info.control_bounds.lower(1) = 0.0;  // v: [0, 3] -> 1/4
  info.control_bounds.upper(1) = 3.0;
  info.control_rate_bounds.upper(1) = 2.0;
  info.boundary_names = {"close_a", "close_c"};
  info.path_names = {"load"};
  info.path_bounds = Bounds{Vector::Constant(1, -inf), Vector::Constant(1, 50.0)};  // -> 1/64
  return std::make_shared<AutoDiffOcp<CoupledModel>>(CoupledModel{}, info);
}

std::string error_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "(no error)";
}

TEST(ScaleFromBounds, IsTheReciprocalOfTheLargestFiniteMagnitudeAsAPowerOfTwo) {
  const double inf = std::numeric_limits<double>::infinity();
  EXPECT_EQ(scale_from_bounds(0.0, 1000.0), 1.0 / 1024.0);
  EXPECT_EQ(scale_from_bounds(-1500.0, 20.0), 1.0 / 2048.0);  // log2 1500 = 10.55
  EXPECT_EQ(scale_from_bounds(-inf, 0.1), 8.0);               // log2 0.1 = -3.3
  EXPECT_EQ(scale_from_bounds(3.0, 3.0), 0.25);
  EXPECT_EQ(scale_from_bounds(-inf, inf), 1.0);
  EXPECT_EQ(scale_from_bounds(0.0, 0.0), 1.0);
  EXPECT_EQ(scale_from_bounds(0.0, inf, 7.0), 7.0);
}

TEST(CollocationScaling, AutomaticScalesFollowTheBoundsAndApplyToTheirRows) {
  const auto ocp = scaled_model();
  const CollocationMethod method = CollocationMethod::kHermiteSimpson;
  const Collocation unscaled(ocp, method, CollocationMesh::uniform(3, method));
  EXPECT_TRUE(unscaled.scaling().identity());  // the default mode: none
  CollocationOptions options;
  options.scaling.mode = ScalingMode::kAutomatic;
  const Collocation c(ocp, method, CollocationMesh::uniform(3, method), options);
  const NlpScaling& s = c.scaling();
  ASSERT_EQ(s.variables.size(), c.num_variables());
  ASSERT_EQ(s.constraints.size(), c.num_constraints());
  EXPECT_EQ(s.objective, 1.0);
  EXPECT_FALSE(s.identity());
  for (int j = 0; j < c.num_points(); ++j) {
    EXPECT_EQ(s.variables(c.state_index(j) + 0), 1.0 / 1024.0);
    EXPECT_EQ(s.variables(c.state_index(j) + 1), 2.0);  // b(0) = 0.4 fixed: log2 0.4 = -1.3
    EXPECT_EQ(s.variables(c.state_index(j) + 2), 16.0);
    EXPECT_EQ(s.variables(c.control_index(j) + 0), 1.0);
    EXPECT_EQ(s.variables(c.control_index(j) + 1), 0.25);
  }
  EXPECT_EQ(s.variables(c.p_offset()), 0.5);   // p in [-2, 2]
  EXPECT_EQ(s.variables(c.tf_index()), 0.25);  // tf in [0.5, 3]
  // Defects like their state, boundary rows [0, 0] unscaled, path rows by their bounds, control
  // rows (value and rate rows of v) like their channel.
  for (int r = 0; r < c.boundary_row(); ++r)
    EXPECT_EQ(s.constraints(r), s.variables(r % 3)) << "defect row " << r;
  EXPECT_EQ(s.constraints(c.boundary_row()), 1.0);
  EXPECT_EQ(s.constraints(c.boundary_row() + 1), 1.0);
  for (int j = 0; j < c.num_points(); ++j) EXPECT_EQ(s.constraints(c.path_row(j)), 1.0 / 64.0);
  ASSERT_GT(c.num_constraints(), c.control_row());
  for (int r = c.control_row(); r < c.num_constraints(); ++r) EXPECT_EQ(s.constraints(r), 0.25);
}

TEST(CollocationScaling, NoneIsTheIdentityAndOverridesReplaceTheirScales) {
  const auto ocp = scaled_model();
  const CollocationMethod method = CollocationMethod::kTrapezoidal;
  CollocationOptions options;
  const Collocation none(ocp, method, CollocationMesh::uniform(2, method), options);
  EXPECT_TRUE(none.scaling().identity());

  for (const std::string& text :
       {"state.c=0.5", "control.v=2", "parameter.p=3", "constraint.load=0.125",
        "constraint.close_c=10", "tf=0.1", "objective=1e-2"})
    parse_scaling_override(text, options.scaling);
  const Collocation c(ocp, method, CollocationMesh::uniform(2, method), options);
  const NlpScaling& s = c.scaling();
  EXPECT_EQ(s.variables(c.state_index(1) + 0), 1.0);  // mode none: not overridden
  EXPECT_EQ(s.variables(c.state_index(1) + 2), 0.5);
  EXPECT_EQ(s.variables(c.control_index(2) + 1), 2.0);
  EXPECT_EQ(s.variables(c.p_offset()), 3.0);
  EXPECT_EQ(s.variables(c.tf_index()), 0.1);
  EXPECT_EQ(s.objective, 1e-2);
  EXPECT_EQ(s.constraints(2), 0.5);  // interval 0's defect of c
  EXPECT_EQ(s.constraints(c.boundary_row()), 1.0);
  EXPECT_EQ(s.constraints(c.boundary_row() + 1), 10.0);
  EXPECT_EQ(s.constraints(c.path_row(0)), 0.125);
  for (int r = c.control_row(); r < c.num_constraints(); ++r) EXPECT_EQ(s.constraints(r), 2.0);

  options.scaling.mode = ScalingMode::kAutomatic;
  const Collocation a(ocp, method, CollocationMesh::uniform(2, method), options);
  EXPECT_EQ(a.scaling().variables(a.state_index(1) + 0), 1.0 / 1024.0);
  EXPECT_EQ(a.scaling().variables(a.state_index(1) + 2), 0.5);
}

TEST(CollocationScaling, BadOverridesAreRefusedNamingThem) {
  const auto ocp = scaled_model();
  const CollocationMethod method = CollocationMethod::kTrapezoidal;
  auto build = [&](const ScalingOptions& so) {
    return error_of([&] {
      CollocationOptions options;
      options.scaling = so;
      const Collocation c(ocp, method, CollocationMesh::uniform(2, method), options);
    });
  };
  ScalingOptions so;
  so.states["q"] = 1.0;
  EXPECT_EQ(build(so), "ScalingOptions.states: the OCP has no state named 'q' (it has a, b, c)");
  so = {};
  so.constraints["nope"] = 1.0;
  EXPECT_EQ(build(so),
            "ScalingOptions.constraints: the OCP has no boundary or path constraint named 'nope' "
            "(it has close_a, close_c, load)");
  so = {};
  so.controls["v"] = -1.0;
  EXPECT_EQ(build(so), "ScalingOptions.controls[v] must be finite and > 0, got -1");
  so = {};
  so.parameters["p"] = std::numeric_limits<double>::quiet_NaN();
  EXPECT_EQ(build(so), "ScalingOptions.parameters[p] must be finite and > 0, got nan");
  so = {};
  so.tf = 0.0;
  EXPECT_EQ(build(so), "ScalingOptions.tf must be finite and > 0, got 0");
  so = {};
  so.objective = std::numeric_limits<double>::infinity();
  EXPECT_EQ(build(so), "ScalingOptions.objective must be finite and > 0, got inf");

  ScalingOptions parsed;
  auto parse = [&](const std::string& text) {
    return error_of([&] { parse_scaling_override(text, parsed); });
  };
  EXPECT_EQ(parse("state.h"),
            "expected KIND.NAME=VALUE, tf=VALUE or objective=VALUE, got 'state.h'");
  EXPECT_EQ(parse("state.h=abc"), "'state.h=abc': the scale 'abc' is not a number");
  EXPECT_EQ(parse("state.h=1e-3x"), "'state.h=1e-3x': the scale '1e-3x' is not a number");
  EXPECT_EQ(parse("state.h=0"), "'state.h=0': the scale must be finite and > 0");
  EXPECT_EQ(parse("state.h=-2"), "'state.h=-2': the scale must be finite and > 0");
  EXPECT_EQ(parse("state.h=inf"), "'state.h=inf': the scale must be finite and > 0");
  EXPECT_EQ(parse("state.=1"), "'state.=1': no name after 'state.'");
  EXPECT_EQ(parse("mass.m=1"),
            "'mass.m=1': expected state., control., parameter., constraint., tf or objective "
            "before '='");
  EXPECT_TRUE(parsed.states.empty());
  EXPECT_EQ(error_of([] { parse_scaling_mode("automatic-bounds"); }),
            "expected a scaling mode auto or none, got 'automatic-bounds'");
  EXPECT_EQ(parse_scaling_mode("none"), ScalingMode::kNone);
  EXPECT_EQ(parse_scaling_mode("auto"), ScalingMode::kAutomatic);
}

}  // namespace
}  // namespace updraft
