// Adam's state in a checkpoint group: datasets m.<i> and v.<i> per parameter slot (in the order
// the groups were added) and the attribute `steps`.
#include "prefmarl/core/error.hpp"
#include "prefmarl/nn/optim.hpp"

namespace prefmarl::nn {

void Adam::SaveState(h5::Group& group) const {
  group.SetAttribute("steps", steps_);
  group.SetAttribute("slots", static_cast<int64_t>(slots_.size()));
  for (std::size_t i = 0; i < slots_.size(); ++i) {
    const Slot& slot = slots_[i];
    const std::vector<uint64_t> shape{static_cast<uint64_t>(slot.m.rows()), static_cast<uint64_t>(slot.m.cols())};
    group.WriteChecked("m." + std::to_string(i), shape, slot.m.data());
    group.WriteChecked("v." + std::to_string(i), shape, slot.v.data());
  }
}

void Adam::LoadState(const h5::Group& group) {
  const int64_t slots = group.GetIntAttribute("slots");
  if (slots != static_cast<int64_t>(slots_.size())) {
    throw FileError(group.Where() + ": optimizer state for " + std::to_string(slots) + " parameters, this one has " +
                    std::to_string(slots_.size()));
  }
  for (std::size_t i = 0; i < slots_.size(); ++i) {
    Slot& slot = slots_[i];
    for (const char* which : {"m.", "v."}) {
      const std::string name = which + std::to_string(i);
      std::vector<uint64_t> shape;
      const std::vector<float> data = group.ReadChecked(name, &shape);
      Matrix& target = which[0] == 'm' ? slot.m : slot.v;
      if (shape.size() != 2 || shape[0] != static_cast<uint64_t>(target.rows()) ||
          shape[1] != static_cast<uint64_t>(target.cols())) {
        throw FileError(group.Where(name) + ": shape does not match parameter '" + slot.parameter->name + "' (" +
                        std::to_string(target.rows()) + " x " + std::to_string(target.cols()) + ")");
      }
      std::copy(data.begin(), data.end(), target.data());
    }
  }
  steps_ = group.GetIntAttribute("steps");
}

}  // namespace prefmarl::nn
