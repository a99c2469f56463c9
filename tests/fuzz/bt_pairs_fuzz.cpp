// The comparisons file of `prefmarl bt-fit` (bt_pairs.hpp). A file that is read must be what
// FitBradleyTerry accepts: items sorted and distinct, each comparison's two items different and
// in range, every count finite and >= 0.
#include <algorithm>
#include <cmath>

#include "fuzz_target.hpp"
#include "prefmarl/core/bt_pairs.hpp"
#include "prefmarl/core/error.hpp"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace prefmarl;
  BtPairsFile file;
  try {
    file = ReadBtPairsFile(fuzz::WriteInput(data, size, "pairs.csv"));
  } catch (const Error&) {
    return 0;
  }
  const auto items = static_cast<int32_t>(file.items.size());
  fuzz::Require(std::adjacent_find(file.items.begin(), file.items.end(), std::greater_equal<>()) == file.items.end(),
                "items sorted and distinct");
  fuzz::Require(file.first_line.size() == file.items.size(), "a first line per item");
  fuzz::Require(!file.comparisons.empty(), "at least one comparison");
  for (const BtComparison& c : file.comparisons) {
    fuzz::Require(c.winner >= 0 && c.winner < items && c.loser >= 0 && c.loser < items, "items in range");
    fuzz::Require(c.winner != c.loser, "two different items");
    fuzz::Require(std::isfinite(c.count) && c.count >= 0.0, "a finite count >= 0");
  }
  return 0;
}
