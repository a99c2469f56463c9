#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <limits>

#include "prefmarl/core/error.hpp"
#include "prefmarl/nn/io.hpp"
#include "support/file_damage.hpp"

namespace prefmarl::nn {
namespace {

std::string TempPath(const std::string& name) {
  return (std::filesystem::temp_directory_path() / ("prefmarl_nn_" + name + ".h5")).string();
}

std::string LoadError(const std::string& path, Module& module) {
  try {
    LoadParameters(path, module);
  } catch (const FileError& e) {
    return e.what();
  }
  return "";
}

TEST(Parameters, SaveLoadRoundTripByName) {
  Mlp saved({4, 8, 2}, Activation::kTanh);
  Gru gru_saved(3, 5);
  Rng rng(1);
  saved.Init(rng, 1.4f, 0.5f);
  gru_saved.Init(rng);
  const std::string path = TempPath("round_trip");
  {
    h5::File file = h5::File::Create(path);
    h5::Group actor = file.Root().CreateGroup("actor");
    SaveParameters(actor, saved);
    h5::Group gru = file.Root().CreateGroup("gru");
    SaveParameters(gru, gru_saved);
    file.Commit();
  }
  Mlp loaded({4, 8, 2}, Activation::kTanh);
  Gru gru_loaded(3, 5);
  {
    const h5::File file = h5::File::OpenReadOnly(path);
    LoadParameters(file.Root().OpenGroup("actor"), loaded);
    LoadParameters(file.Root().OpenGroup("gru"), gru_loaded);
    EXPECT_EQ(file.Root().OpenGroup("gru").GetStringAttribute("kind"), "gru");
  }
  const auto a = saved.NamedParameters(), b = loaded.NamedParameters();
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t i = 0; i < a.size(); ++i) EXPECT_EQ(a[i].second->value, b[i].second->value) << a[i].first;
  EXPECT_EQ(gru_saved.Parameters()[1]->value, gru_loaded.Parameters()[1]->value);
  std::filesystem::remove(path);
}

TEST(Parameters, MismatchNamesParameterAndBothShapes) {
  Linear small(4, 3);
  const std::string path = TempPath("mismatch");
  SaveParameters(path, small);
  // Same kind and shape text but a different bias length: edit the file's shape to provoke it.
  {
    Linear other(4, 2);
    EXPECT_NE(LoadError(path, other).find("holds a 'linear' of shape 4-3, expected a 'linear' of shape 4-2"),
              std::string::npos)
        << LoadError(path, other);
    Mlp mlp({4, 3}, Activation::kTanh);
    EXPECT_NE(LoadError(path, mlp).find("expected a 'mlp'"), std::string::npos);
  }
  {
    // A file whose declared shape matches but whose weight does not.
    h5::File file = h5::File::Create(path);
    file.Root().SetAttribute("format", std::string("prefmarl.nn.parameters"));
    file.Root().SetAttribute("version", int64_t{1});
    file.Root().SetAttribute("kind", std::string("linear"));
    file.Root().SetAttribute("shape", std::string("4-3"));
    const std::vector<float> w(2 * 4, 0.0f), b(3, 0.0f);
    file.Root().Write<float>("weight", {2, 4}, w.data());
    file.Root().Write<float>("bias", {1, 3}, b.data());
    file.Commit();
  }
  const std::string error = LoadError(path, small);
  EXPECT_NE(error.find("parameter 'weight' has shape [2, 4] in the file, the module expects [3, 4]"), std::string::npos)
      << error;
  std::filesystem::remove(path);
}

TEST(Parameters, AnArrayChangedInTheFileIsRefusedNamingFileAndArray) {
  Mlp saved({54, 64, 3}, Activation::kTanh);
  Rng rng(2);
  saved.Init(rng, 1.4f, 0.5f);
  const Matrix& largest = saved.NamedParameters()[0].second->value;  // layers.0.weight, [64, 54]
  const std::string path = TempPath("flipped");
  SaveParameters(path, saved);
  Mlp loaded({54, 64, 3}, Activation::kTanh);
  EXPECT_EQ(LoadError(path, loaded), "");
  EXPECT_EQ(loaded.NamedParameters()[0].second->value, largest);

  // 16 bytes flipped in the middle of the largest array.
  testing::FlipArrayMiddle(path, largest.data(), static_cast<std::size_t>(largest.size()));
  Mlp untouched({54, 64, 3}, Activation::kTanh);
  const Matrix before = untouched.NamedParameters()[0].second->value;
  const std::string error = LoadError(path, untouched);
  EXPECT_EQ(error.rfind(path + ":/layers.0.weight: the array does not match its checksum", 0), 0u) << error;
  EXPECT_EQ(error.find('\n'), std::string::npos) << error;
  EXPECT_EQ(untouched.NamedParameters()[0].second->value, before);  // a refused load changes nothing

  // One weight set to NaN in place.
  SaveParameters(path, saved);
  const float nan = std::numeric_limits<float>::quiet_NaN();
  const Matrix& second = saved.NamedParameters()[2].second->value;  // layers.1.weight
  testing::PatchArrayInFile(path, second.data(), static_cast<std::size_t>(second.size()), 4,
                            std::string(reinterpret_cast<const char*>(&nan), sizeof(nan)));
  EXPECT_EQ(LoadError(path, loaded).rfind(path + ":/layers.1.weight: the array does not match its checksum", 0), 0u)
      << LoadError(path, loaded);
  std::filesystem::remove(path);
}

TEST(Parameters, NonFiniteWeightsAreRefusedAlsoWithAMatchingChecksum) {
  Linear saved(4, 3);
  saved.NamedParameters()[0].second->value(1, 2) = std::numeric_limits<float>::infinity();
  const std::string path = TempPath("infinite");
  SaveParameters(path, saved);
  Linear loaded(4, 3);
  EXPECT_EQ(LoadError(path, loaded), path + ":/weight: element [1, 2] is infinite; a model's arrays must hold finite values");
  std::filesystem::remove(path);
}

// A file from before arrays carried checksums loads; its arrays are still checked for NaN.
TEST(Parameters, AFileWithoutChecksumsLoadsButNotWithNan) {
  const std::string path = TempPath("unchecked");
  const auto write = [&](float bias) {
    h5::File file = h5::File::Create(path);
    file.Root().SetAttribute("format", std::string("prefmarl.nn.parameters"));
    file.Root().SetAttribute("version", int64_t{1});
    file.Root().SetAttribute("kind", std::string("linear"));
    file.Root().SetAttribute("shape", std::string("2-1"));
    const std::vector<float> w = {0.5f, -0.25f};
    file.Root().Write<float>("weight", {1, 2}, w.data());
    file.Root().Write<float>("bias", {1, 1}, &bias);
    file.Commit();
  };
  write(0.125f);
  Linear loaded(2, 1);
  EXPECT_EQ(LoadError(path, loaded), "");
  EXPECT_EQ(loaded.NamedParameters()[1].second->value(0, 0), 0.125f);
  write(std::nanf(""));
  EXPECT_EQ(LoadError(path, loaded), path + ":/bias: element [0, 0] is nan; a model's arrays must hold finite values");
  std::filesystem::remove(path);
}

}  // namespace
}  // namespace prefmarl::nn
