// `prefmarl new-plugin`: the files it writes, and its refusals (one line, nothing written).
// Building what it writes is tests/new_plugin.
#include <filesystem>
#include <fstream>
#include <sstream>

#include <gtest/gtest.h>

#include "support/process.hpp"

namespace prefmarl {
namespace {

namespace fs = std::filesystem;

std::string Read(const fs::path& path) {
  std::ifstream in(path);
  std::stringstream text;
  text << in.rdbuf();
  return text.str();
}

TEST(NewPluginCli, WritesThePluginItsBuildAndItsTest) {
  const fs::path dir = fs::path(testing::ProcessTempDir("new_plugin")) / "my_rule";
  fs::remove_all(dir);
  fs::create_directories(dir);  // an empty folder is fine
  const auto r = testing::RunCli("new-plugin evaluator my_rule --out " + dir.string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("prefmarl check-plugin " + (dir / "build/plugins/prefmarl_my_rule.so").string()), std::string::npos)
      << r.output;
  // The printed configure command names this build's package configuration, ready to paste.
  const std::string option = "-Dprefmarl_DIR=";
  const auto at = r.output.find(option);
  ASSERT_NE(at, std::string::npos) << r.output;
  const fs::path package(r.output.substr(at + option.size(), r.output.find_first_of(" \n", at) - at - option.size()));
  EXPECT_TRUE(fs::is_regular_file(package / "prefmarlConfig.cmake")) << r.output;
  EXPECT_EQ(fs::canonical(package), fs::canonical(PREFMARL_BINARY_DIR)) << r.output;
  std::vector<std::string> files;
  for (const auto& entry : fs::directory_iterator(dir)) files.push_back(entry.path().filename().string());
  std::sort(files.begin(), files.end());
  EXPECT_EQ(files, (std::vector<std::string>{"CMakeLists.txt", "my_rule.cpp", "my_rule_test.cpp"}));
  EXPECT_EQ(std::count_if(fs::directory_iterator(dir.parent_path()), fs::directory_iterator(), [](const auto&) { return true; }), 1)
      << "a staging folder was left beside it";
  const std::string cmake = Read(dir / "CMakeLists.txt"), source = Read(dir / "my_rule.cpp");
  EXPECT_NE(cmake.find("prefmarl_add_plugin(my_rule SOURCES my_rule.cpp LIBRARIES prefmarl::usv_domain)"), std::string::npos)
      << cmake;
  EXPECT_NE(source.find("class MyRule final : public prefmarl::Evaluator"), std::string::npos);
  EXPECT_NE(source.find("PREFMARL_PLUGIN(\"my_rule\")"), std::string::npos);
  for (const std::string& text : {cmake, source, Read(dir / "my_rule_test.cpp")}) {
    EXPECT_EQ(text.find('@'), std::string::npos) << "a placeholder was left: " << text;
  }
  // A reward model links the neural-network core too.
  const fs::path model = dir.parent_path() / "my_model";
  fs::remove_all(model);
  ASSERT_EQ(testing::RunCli("new-plugin reward_model my_model --out " + model.string()).exit_code, 0);
  EXPECT_NE(Read(model / "CMakeLists.txt").find("prefmarl_add_plugin(my_model SOURCES my_model.cpp LIBRARIES prefmarl::reward)"),
            std::string::npos);
  // A query selector links the framework only.
  const fs::path selector = dir.parent_path() / "my_selector";
  fs::remove_all(selector);
  ASSERT_EQ(testing::RunCli("new-plugin query_selector my_selector --out " + selector.string()).exit_code, 0);
  EXPECT_NE(Read(selector / "CMakeLists.txt").find("prefmarl_add_plugin(my_selector SOURCES my_selector.cpp)"),
            std::string::npos);
  EXPECT_NE(Read(selector / "my_selector.cpp").find("class MySelector final : public prefmarl::QuerySelector"),
            std::string::npos);
  // A teacher derives from the Teacher interface and tests itself against an evaluator.
  const fs::path teacher = dir.parent_path() / "my_teacher";
  fs::remove_all(teacher);
  ASSERT_EQ(testing::RunCli("new-plugin teacher my_teacher --out " + teacher.string()).exit_code, 0);
  EXPECT_NE(Read(teacher / "my_teacher.cpp").find("class MyTeacher final : public prefmarl::Teacher"), std::string::npos);
  EXPECT_NE(Read(teacher / "my_teacher_test.cpp").find("PassesConformance(\"teacher\", \"my_teacher\")"),
            std::string::npos);
}

TEST(NewPluginCli, RefusesABadNameOrAFolderInUse) {
  const fs::path base = testing::ProcessTempDir("new_plugin_refusals");
  testing::ExpectRefusal("new-plugin evaluator 9lives --out " + (base / "a").string(),
                         "new-plugin: NAME '9lives' is not an identifier; expected a letter or '_' followed by letters, "
                         "digits or '_' (e.g. my_rule)",
                         (base / "a").string());
  testing::ExpectRefusal("new-plugin evaluator 'my-rule' --out " + (base / "b").string(), "NAME 'my-rule' is not an identifier",
                         (base / "b").string());
  const fs::path used = base / "used";
  fs::create_directories(used);
  std::ofstream(used / "notes.txt") << "mine\n";
  testing::ExpectRefusal("new-plugin environment my_env --out " + used.string(),
                         "new-plugin: --out " + used.string() + " exists and is not an empty folder; name a new or an empty one",
                         (used / "CMakeLists.txt").string());
  EXPECT_EQ(Read(used / "notes.txt"), "mine\n");
  EXPECT_EQ(std::count_if(fs::directory_iterator(base), fs::directory_iterator(), [](const auto&) { return true; }), 1)
      << "something was written beside the refused folder";
  const auto r = testing::RunCli("new-plugin policy my_policy --out " + (base / "c").string());
  EXPECT_EQ(r.exit_code, 64) << r.output;
  EXPECT_NE(r.output.find("kind: policy not in {evaluator,reward_model,environment,query_selector,teacher}"), std::string::npos) << r.output;
}

}  // namespace
}  // namespace prefmarl
