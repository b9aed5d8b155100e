#pragma once
// Umbrella header of the bipedpbc library.
#include "bipedpbc/errors.hpp"
#include "bipedpbc/hamiltonian.hpp"
#include "bipedpbc/model.hpp"
#include "bipedpbc/ode.hpp"
#include "bipedpbc/parameters.hpp"
#include "bipedpbc/types.hpp"
#include "bipedpbc/version.hpp"
