#pragma once
// Umbrella header of the bipedpbc library.
#include "bipedpbc/controllers.hpp"
#include "bipedpbc/errors.hpp"
#include "bipedpbc/gait.hpp"
#include "bipedpbc/hamiltonian.hpp"
#include "bipedpbc/model.hpp"
#include "bipedpbc/ode.hpp"
#include "bipedpbc/parameters.hpp"
#include "bipedpbc/simulator.hpp"
#include "bipedpbc/setup.hpp"
#include "bipedpbc/types.hpp"
#include "bipedpbc/version.hpp"
#include "bipedpbc/zero_dynamics.hpp"
