#pragma once
/// @file
/// Umbrella for the dynamics and estimation of eq. 17 / eqs. 30-34, Eigen only (the list is in
/// the header's own comment).
// Umbrella for the dynamics and estimation of eq. 17 / eqs. 30-34, Eigen only: the second-order
// system (Rayleigh damping, lumped mass), the dense state space (exact discretisation, Van
// Loan), the modal path (closed-form oscillator steps), Newmark time stepping, and the Kalman
// filter, RTS smoother and H-infinity filter. The lowest modes of large sparse models:
// efg/dynamics/sparse_modes.hpp (component efg::spectra, the only header that includes Spectra).

#include "efg/dynamics/modal.hpp"
#include "efg/dynamics/newmark.hpp"
#include "efg/dynamics/second_order.hpp"
#include "efg/dynamics/state_space.hpp"
#include "efg/estimation/h_infinity.hpp"
#include "efg/estimation/kalman.hpp"
#include "efg/estimation/smoother.hpp"
