// The Communicator over MPI_COMM_WORLD (built only with PREFMARL_WITH_MPI). Internal to the
// framework: WorldCommunicator() is the way in, so no other code sees MPI.
#pragma once

#include <memory>

#include "prefmarl/core/communicator.hpp"

namespace prefmarl {

// Initialises MPI (one thread calls it) and returns its world; MPI is finalised when the returned
// object is destroyed.
std::unique_ptr<Communicator> MakeMpiWorld();

}  // namespace prefmarl
