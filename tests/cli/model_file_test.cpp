// A damaged model file at the command line: refused in one line naming the file and the array,
// never played or scored.
#include <algorithm>
#include <filesystem>
#include <limits>

#include <gtest/gtest.h>

#include "prefmarl/core/hdf5.hpp"
#include "support/file_damage.hpp"
#include "support/process.hpp"

namespace prefmarl::testing {
namespace {

namespace fs = std::filesystem;

const std::string kBase = std::string(PREFMARL_SOURCE_DIR) + "/models/base/policy.h5";
constexpr const char* kLargest = "policy/actor/layers.0.weight";

std::vector<float> BaseArray() {
  const h5::File file = h5::File::OpenReadOnly(kBase);
  return file.Root().Read<float>(kLargest);
}

std::string Copy(const std::string& name) {
  const std::string path = ProcessTempDir("model_file") + "/" + name;
  fs::copy_file(kBase, path, fs::copy_options::overwrite_existing);
  return path;
}

void ExpectRefused(const std::string& policy, const std::string& expected) {
  const CommandResult r = RunCli("evaluate --policy " + policy + " --episodes 4 --seed 1");
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_NE(r.output.find("prefmarl: error: " + policy + ":/" + kLargest + ": " + expected), std::string::npos)
      << r.output;
  EXPECT_EQ(std::count(r.output.begin(), r.output.end(), '\n'), 1) << r.output;
}

TEST(ModelFile, TheCommittedBasePolicyCarriesChecksumsAndPlays) {
  const CommandResult r = RunCli("evaluate --policy " + kBase + " --episodes 4 --seed 1");
  EXPECT_EQ(r.exit_code, 0) << r.output;
  EXPECT_EQ(r.output.find("checksum"), std::string::npos) << r.output;  // no warning of a file without them
}

TEST(ModelFile, EvaluateRefusesAPolicyWithFlippedBytes) {
  const std::vector<float> weights = BaseArray();
  const std::string flipped = Copy("flipped.h5");
  FlipArrayMiddle(flipped, weights.data(), weights.size());
  ExpectRefused(flipped, "the array does not match its checksum");
}

TEST(ModelFile, EvaluateRefusesAPolicyWithAWeightSetToNan) {
  const std::vector<float> weights = BaseArray();
  const std::string nan_policy = Copy("nan.h5");
  const float nan = std::numeric_limits<float>::quiet_NaN();
  PatchArrayInFile(nan_policy, weights.data(), weights.size(), 400,
                   std::string(reinterpret_cast<const char*>(&nan), sizeof(nan)));
  ExpectRefused(nan_policy, "the array does not match its checksum");
}

}  // namespace
}  // namespace prefmarl::testing
