// The HDF5 layer: round trips, extendible datasets, attributes, and failures that name the file.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "prefmarl/core/error.hpp"
#include "prefmarl/core/hdf5.hpp"

namespace prefmarl {
namespace {

std::string TempPath(const std::string& name) {
  const std::string dir = std::string(PREFMARL_BINARY_DIR) + "/tests/framework/h5";
  std::filesystem::create_directories(dir);
  std::filesystem::remove(dir + "/" + name);
  return dir + "/" + name;
}

TEST(Hdf5, RoundTripOfDatasetsGroupsAndAttributes) {
  const std::string path = TempPath("roundtrip.h5");
  {
    auto file = h5::File::Create(path);
    EXPECT_FALSE(std::filesystem::exists(path));  // written under a temporary name until Commit
    auto group = file.Root().CreateGroup("params");
    const std::vector<float> w = {1, 2, 3, 4, 5, 6};
    group.Write("w", {2, 3}, w.data());
    group.SetAttribute("kind", std::string("mlp"));
    group.SetAttribute("rows", int64_t{2});
    group.SetAttribute("scale", 0.5);
    file.Root().CreateExtendible("rows", h5::Type::kInt32, {2}, 4);
    const std::vector<int32_t> a = {1, 2, 3, 4}, b = {5, 6};
    file.Root().Append("rows", a.data(), 2);
    file.Root().Append("rows", b.data(), 1);
    file.Commit();
  }
  auto file = h5::File::OpenReadOnly(path);
  auto group = file.Root().OpenGroup("params");
  std::vector<uint64_t> shape;
  EXPECT_EQ(group.Read<float>("w", &shape), (std::vector<float>{1, 2, 3, 4, 5, 6}));
  EXPECT_EQ(shape, (std::vector<uint64_t>{2, 3}));
  EXPECT_EQ(group.GetStringAttribute("kind"), "mlp");
  EXPECT_EQ(group.GetIntAttribute("rows"), 2);
  EXPECT_DOUBLE_EQ(group.GetDoubleAttribute("scale"), 0.5);
  EXPECT_EQ(file.Root().Read<int32_t>("rows", &shape), (std::vector<int32_t>{1, 2, 3, 4, 5, 6}));
  EXPECT_EQ(shape, (std::vector<uint64_t>{3, 2}));
  EXPECT_EQ(file.Root().Children(), (std::vector<std::string>{"params", "rows"}));
}

// A process killed right after Commit() leaves on disk exactly what the file holds at that
// moment; a copy of the bytes is what a later reader (a --resume) would open. The groups are
// still in scope, as in a checkpoint writer whose groups outlive the Commit() call.
TEST(Hdf5, ACommittedFileIsCompleteOnDiskWhileItsGroupsAreStillOpen) {
  const std::string path = TempPath("committed.h5");
  const std::string copy = TempPath("committed_copy.h5");
  auto file = h5::File::Create(path);
  auto group = file.Root().CreateGroup("policy");
  auto inner = group.CreateGroup("actor");
  const std::vector<float> w(1000, 0.25f);
  inner.Write("weight", {10, 100}, w.data());
  group.SetAttribute("component", std::string("ippo"));
  file.Commit();
  std::filesystem::copy_file(path, copy);  // the state a kill -9 here would leave
  const auto reread = h5::File::OpenReadOnly(copy);
  EXPECT_EQ(reread.Root().OpenGroup("policy").GetStringAttribute("component"), "ippo");
  EXPECT_EQ(reread.Root().OpenGroup("policy").OpenGroup("actor").Read<float>("weight"), w);
}

TEST(Hdf5, UncommittedFileLeavesNothingBehind) {
  const std::string path = TempPath("abandoned.h5");
  {
    auto file = h5::File::Create(path);
    const std::vector<float> w = {1};
    file.Root().Write("w", {1}, w.data());
  }
  EXPECT_FALSE(std::filesystem::exists(path));
  EXPECT_FALSE(std::filesystem::exists(path + ".tmp"));
}

std::string OpenError(const std::string& path) {
  try {
    h5::File::OpenReadOnly(path);
  } catch (const FileError& e) {
    return e.what();
  }
  return "";
}

TEST(Hdf5, MissingForeignAndTruncatedFilesAreNamed) {
  EXPECT_NE(OpenError(TempPath("none.h5")).find("none.h5: no such file"), std::string::npos);
  const std::string foreign = TempPath("foreign.h5");
  std::ofstream(foreign) << "not an hdf5 file";
  EXPECT_NE(OpenError(foreign).find("foreign.h5: not an HDF5 file"), std::string::npos);

  const std::string whole = TempPath("whole.h5");
  {
    auto file = h5::File::Create(whole);
    std::vector<float> big(100000, 1.0f);
    file.Root().Write("big", {100000}, big.data());
    file.Commit();
  }
  const std::string cut = TempPath("cut.h5");
  std::filesystem::copy_file(whole, cut, std::filesystem::copy_options::overwrite_existing);
  std::filesystem::resize_file(cut, std::filesystem::file_size(whole) / 2);
  std::string message = OpenError(cut);
  if (message.empty()) {
    // Some truncations still open; reading the data must then fail with the file named.
    auto file = h5::File::OpenReadOnly(cut);
    try {
      file.Root().Read<float>("big");
    } catch (const FileError& e) {
      message = e.what();
    }
  }
  EXPECT_NE(message.find("cut.h5"), std::string::npos) << message;
}

TEST(Hdf5, MissingDatasetNamesFileAndPath) {
  const std::string path = TempPath("missing.h5");
  {
    auto file = h5::File::Create(path);
    file.Root().CreateGroup("g");
    file.Commit();
  }
  auto file = h5::File::OpenReadOnly(path);
  try {
    file.Root().OpenGroup("g").Read<float>("w");
    FAIL();
  } catch (const FileError& e) {
    EXPECT_NE(std::string(e.what()).find("missing.h5:/g/w: missing dataset 'w'"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace prefmarl
