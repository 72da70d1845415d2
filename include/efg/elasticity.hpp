#pragma once
/// @file
/// Umbrella for EFG 2D linear elasticity with Eigen's own sparse solvers (the list is in the
/// header's own comment).
// Umbrella for EFG 2D linear elasticity with Eigen's own sparse solvers: geometry, background
// cells and boundary quadrature, weak-form assembly (plain or variationally consistent
// integration) with penalty, multiplier or Nitsche conditions, the SimplicialLDLT, SparseLU
// and near-symmetric solver wrappers, and post-processing. Eigen (+ nanoflann) only.
// CHOLMOD: efg/solve/cholmod.hpp (component efg::cholmod); FEM reference: efg/fem/*.hpp.

#include "efg/efg.hpp"

#include "efg/geometry/domain.hpp"
#include "efg/geometry/node_generators.hpp"
#include "efg/integration/boundary.hpp"
#include "efg/integration/gauss.hpp"
#include "efg/integration/quadtree.hpp"

#include "efg/assembly/elasticity.hpp"
#include "efg/assembly/lagrange.hpp"
#include "efg/assembly/material.hpp"
#include "efg/assembly/nitsche.hpp"
#include "efg/assembly/penalty.hpp"
#include "efg/assembly/sparsity.hpp"
#include "efg/post/exact_solutions.hpp"
#include "efg/post/fields.hpp"
#include "efg/solve/general.hpp"
#include "efg/solve/linear.hpp"
#include "efg/solve/near_symmetric.hpp"
