// in_place.cpp — fast::inPlaceHalves, the selection of the in-place steps (in_place.h).
#include "solvers/fast/in_place.h"

#include "core/fast_paths.h"

namespace partsim::fast {

StateHalves inPlaceHalves(OdeSystem& sys) {
  if (!enabled()) return {};
  StateHalves s{sys.positions(), sys.velocities()};
  return s ? s : StateHalves{};
}

}  // namespace partsim::fast
