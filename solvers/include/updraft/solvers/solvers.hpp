#pragma once
// Umbrella header of the updraft solver layer.

#include "updraft/solvers/direct_shooting.hpp"
#include "updraft/solvers/factory.hpp"
#include "updraft/solvers/hybrid.hpp"
#include "updraft/solvers/problem.hpp"
#include "updraft/solvers/pso.hpp"
#include "updraft/solvers/solver.hpp"
#include "updraft/solvers/test_problems.hpp"
