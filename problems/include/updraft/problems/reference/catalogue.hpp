#pragma once
// The whole reference catalogue (see each header for the problem, its optimum and its source).

#include "updraft/problems/reference/brachistochrone.hpp"
#include "updraft/problems/reference/bryson_denham.hpp"
#include "updraft/problems/reference/goddard.hpp"
#include "updraft/problems/reference/linear_quadratic.hpp"
#include "updraft/problems/reference/particle_steering.hpp"
