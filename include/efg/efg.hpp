#pragma once
/// @file
/// The efg core: everything that needs only Eigen (and nanoflann).
/// Optional components have their own headers: efg/solve/cholmod.hpp (CHOLMOD),
/// efg/vision/*.hpp (OpenCV), efg/io/hdf5.hpp (HDF5).

#include "efg/config.hpp"
#include "efg/error.hpp"

#include "efg/approx/basis.hpp"
#include "efg/approx/mls.hpp"
#include "efg/approx/node_cloud.hpp"
#include "efg/approx/shape_functions.hpp"
#include "efg/approx/support.hpp"
#include "efg/approx/weight.hpp"
