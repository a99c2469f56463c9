// The plugin loader: success, and every failure a user can hit, with the message they get.
#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>

#include "prefmarl/core/error.hpp"
#include "prefmarl/core/evaluator.hpp"
#include "prefmarl/core/plugin.hpp"
#include "prefmarl/core/plugin_loader.hpp"
#include "support/process.hpp"

namespace prefmarl {
namespace {

std::string Fixture(const std::string& name) {
  return std::string(PREFMARL_FIXTURE_DIR) + "/prefmarl_fixture_" + name + ".so";
}

std::string LoadError(const std::string& path, Registry& registry) {
  try {
    LoadPlugin(path, registry);
  } catch (const PluginError& e) {
    return e.what();
  }
  return "";
}

void ExpectContains(const std::string& text, const std::string& part) {
  EXPECT_NE(text.find(part), std::string::npos) << "'" << part << "' not in: " << text;
}

TEST(PluginLoader, LoadsAndCreatesByName) {
  Registry registry;
  LoadPlugin(Fixture("good"), registry);
  ASSERT_TRUE(registry.Contains("evaluator", "fixture_share"));
  EXPECT_EQ(registry.Find("evaluator", "fixture_share").source, Fixture("good"));
  auto evaluator = registry.Create<Evaluator>("fixture_share", YAML::Load("{good_count: 1}"));
  EXPECT_EQ(evaluator->ComponentName(), "fixture_share");
  EXPECT_EQ(evaluator->ResolvedParams().GetInt("good_count"), 1);

  EpisodeRecord episode;
  episode.num_learning = 3;
  episode.num_agents = 4;
  episode.obs_size = 1;
  episode.Allocate(0, false);
  const LabelRecord labels = evaluator->Evaluate(episode);
  ASSERT_EQ(labels.agents.size(), 3u);
  EXPECT_EQ(labels.agents[0].verdict, Verdict::kGood);
  EXPECT_EQ(labels.agents[1].verdict, Verdict::kPoor);
  EXPECT_DOUBLE_EQ(labels.TeamShare(), 1.0 / 3.0);
}

TEST(PluginLoader, ObjectsKeepTheirLibraryLoaded) {
  std::shared_ptr<Evaluator> evaluator;
  {
    Registry registry;
    LoadPlugin(Fixture("good"), registry);
    evaluator = registry.Create<Evaluator>("fixture_share");
  }
  // The registry (and its handle on the library) is gone; the object's code must still be there.
  EpisodeRecord episode;
  episode.num_learning = 2;
  episode.num_agents = 2;
  episode.obs_size = 1;
  episode.Allocate(0, false);
  EXPECT_EQ(evaluator->Evaluate(episode).agents.size(), 2u);
}

TEST(PluginLoader, MissingFileGivesDlerrorAndPath) {
  Registry registry;
  const std::string message = LoadError("/nonexistent/prefmarl_x.so", registry);
  ExpectContains(message, "cannot load plugin library /nonexistent/prefmarl_x.so");
  ExpectContains(message, "No such file");
}

TEST(PluginLoader, UnresolvedSymbolGivesDlerror) {
  Registry registry;
  const std::string message = LoadError(Fixture("unresolved"), registry);
  ExpectContains(message, Fixture("unresolved"));
  ExpectContains(message, "undefined symbol: prefmarl_fixture_symbol_that_does_not_exist");
}

TEST(PluginLoader, LibraryWithoutHookIsNamed) {
  Registry registry;
  const std::string message = LoadError(Fixture("no_hook"), registry);
  ExpectContains(message, Fixture("no_hook"));
  ExpectContains(message, "does not export the symbol 'prefmarl_plugin_hook'");
}

TEST(PluginLoader, WrongApiVersionNamesBothVersions) {
  Registry registry;
  const std::string message = LoadError(Fixture("wrong_version"), registry);
  ExpectContains(message, "plugin API version " + std::to_string(PREFMARL_PLUGIN_API_VERSION + 41));
  ExpectContains(message, "this prefmarl uses version " + std::to_string(PREFMARL_PLUGIN_API_VERSION));
  EXPECT_TRUE(registry.List().empty());
}

TEST(PluginLoader, APluginBuiltForThePreviousApiIsNamedWithWhereToReadWhatChanged) {
  Registry registry;
  const std::string message = LoadError(Fixture("old_version"), registry);
  ExpectContains(message, "plugin library " + Fixture("old_version") + " (plugin 'fixture_old_version') was built for plugin API version " +
                              std::to_string(PREFMARL_PLUGIN_API_VERSION - 1) + " but this prefmarl uses version " +
                              std::to_string(PREFMARL_PLUGIN_API_VERSION));
  ExpectContains(message, "docs/plugins.md, \"Plugin API versions\", says what changed");
  EXPECT_TRUE(registry.List().empty());
}

TEST(PluginLoader, DuplicateNameNamesBothLibrariesAndAddsNothing) {
  Registry registry;
  LoadPlugin(Fixture("good"), registry);
  const std::string message = LoadError(Fixture("duplicate"), registry);
  ExpectContains(message, "duplicate evaluator 'fixture_share'");
  ExpectContains(message, Fixture("good"));
  ExpectContains(message, Fixture("duplicate"));
  // All or nothing: the duplicate library's other component was not added either.
  EXPECT_FALSE(registry.Contains("evaluator", "fixture_unique"));
  // And the contested name is refused from now on rather than served by whichever loaded first.
  try {
    registry.Create<Evaluator>("fixture_share");
    FAIL() << "a contested name was created";
  } catch (const PluginError& e) {
    ExpectContains(e.what(), Fixture("duplicate"));
  }
}

TEST(PluginLoader, FolderLoadSkipsBrokenLibrariesAndRecordsWhy) {
  Registry registry;
  const int loaded = LoadPlugins(registry, {PREFMARL_FIXTURE_DIR});
  // Name order: duplicate loads first, then good clashes with it; the other four are broken.
  EXPECT_EQ(loaded, 1);
  EXPECT_EQ(registry.LoadFailures().size(), 5u);
  EXPECT_EQ(registry.SearchedFolders(), std::vector<std::string>{PREFMARL_FIXTURE_DIR});
}

TEST(PluginLoader, UnknownNameListsAvailableNamesAndFolders) {
  Registry registry;
  LoadPlugins(registry, {PREFMARL_FIXTURE_DIR});
  try {
    registry.Create<Evaluator>("no_such_thing");
    FAIL() << "expected PluginError";
  } catch (const PluginError& e) {
    const std::string message = e.what();
    ExpectContains(message, "unknown evaluator 'no_such_thing'");
    ExpectContains(message, "fixture_");
    ExpectContains(message, PREFMARL_FIXTURE_DIR);
  }
}

TEST(PluginLoader, PluginPathVariableIsSearchedFirst) {
  setenv("PREFMARL_PLUGIN_PATH", "/tmp/a:/tmp/b", 1);
  const auto folders = DefaultPluginFolders();
  unsetenv("PREFMARL_PLUGIN_PATH");
  ASSERT_GE(folders.size(), 3u);
  EXPECT_EQ(folders[0], "/tmp/a");
  EXPECT_EQ(folders[1], "/tmp/b");
}

TEST(PluginLoader, LoadingTheSameLibraryTwiceIsANoOp) {
  Registry registry;
  LoadPlugin(Fixture("good"), registry);
  EXPECT_NO_THROW(LoadPlugin(Fixture("good"), registry));
  EXPECT_EQ(registry.List("evaluator").size(), 1u);
}

// A library that crashes inside dlopen() takes the process with it; the last line then says
// which library it was, and the crash still ends the process as a crash.
TEST(PluginLoader, ACrashWhileLoadingNamesTheLibrary) {
  const std::string library = std::string(PREFMARL_CRASH_FIXTURE_DIR) + "/prefmarl_fixture_crashing.so";
  const auto r = testing::RunCommand("PREFMARL_PLUGIN_PATH=" + std::string(PREFMARL_CRASH_FIXTURE_DIR) + " " +
                                     PREFMARL_CLI + " plugins");
  EXPECT_NE(r.exit_code, 0);
  ExpectContains(r.output, "prefmarl: crashed while loading plugin library " + library + "\n");
  EXPECT_EQ(r.output.find("algorithm:"), std::string::npos) << r.output;
}

}  // namespace
}  // namespace prefmarl
