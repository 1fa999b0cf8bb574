// tools/main.cc: the launcher answers `pulsevs --help` from the command table without
// loading the engine, with the same text the engine prints; everything else reaches the
// engine (lib/libpulsevs_cli.so).
#include <dlfcn.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <iostream>
#include <string>
#include <vector>

#include "tests/test_util.h"

namespace pulsevs {
namespace {

// What the engine itself prints for argv, read from a redirected stdout.
std::string EngineOutput(std::vector<std::string> args, int* status) {
  void* engine = dlopen(PULSEVS_ENGINE, RTLD_NOW | RTLD_LOCAL);
  EXPECT_NE(engine, nullptr) << dlerror();
  if (engine == nullptr) return "";
  using Main = int (*)(int, char**);
  const auto run = reinterpret_cast<Main>(dlsym(engine, "pulsevs_cli_main"));
  EXPECT_NE(run, nullptr);
  const std::string path = (test::TempDir("launcher_test") / "engine.out").string();
  std::fflush(stdout);
  std::cout.flush();
  const int saved = dup(STDOUT_FILENO);
  std::FILE* f = std::fopen(path.c_str(), "w");
  dup2(fileno(f), STDOUT_FILENO);
  std::vector<char*> argv;
  for (std::string& a : args) argv.push_back(a.data());
  argv.push_back(nullptr);
  *status = run(static_cast<int>(args.size()), argv.data());
  std::cout.flush();
  std::fflush(stdout);
  dup2(saved, STDOUT_FILENO);
  close(saved);
  std::fclose(f);
  return test::ReadFile(path);
}

TEST(Launcher, TopLevelHelpIsTheEnginesHelp) {
  std::string out;
  const auto dir = test::TempDir("launcher_test");
  ASSERT_EQ(test::Shell(std::string(PULSEVS_BINARY) + " --help", dir, &out), 0);
  int status = -1;
  const std::string engine = EngineOutput({PULSEVS_BINARY, "--help"}, &status);
  EXPECT_EQ(status, 0);
  EXPECT_EQ(out, engine);
  for (const char* name : {"table", "run", "render", "bench", "pose-study", "sweep", "merge"}) {
    EXPECT_NE(out.find(std::string("\n  ") + name + " "), std::string::npos) << name;
  }
}

TEST(Launcher, CommandsReachTheEngine) {
  std::string out, err;
  const auto dir = test::TempDir("launcher_test");
  // Subcommand help needs the engine's option definitions.
  ASSERT_EQ(test::Shell(std::string(PULSEVS_BINARY) + " run --help", dir, &out), 0);
  EXPECT_NE(out.find("--no-timing"), std::string::npos) << out;
  // Usage errors keep exit status 2.
  EXPECT_EQ(test::Shell(std::string(PULSEVS_BINARY) + " no-such-command", dir, &out, &err), 2);
  EXPECT_EQ(test::Shell(std::string(PULSEVS_BINARY), dir, &out, &err), 2);
  EXPECT_EQ(err, "pulsevs: error: A subcommand is required (see --help)\n");
  EXPECT_EQ(
      test::Shell(std::string(PULSEVS_BINARY) + " run --out x --no-such-flag", dir, &out, &err), 2);
  EXPECT_EQ(err,
            "pulsevs: error: The following argument was not expected: --no-such-flag "
            "(see --help)\n");
}

// A non-UTF-8 argument (it would reach summary.json) is refused before anything runs or is
// written, and the message shows the byte escaped.
TEST(Launcher, NonUtf8ArgumentsAreRefusedBeforeAnyOutput) {
  std::string out, err;
  const auto dir = test::TempDir("launcher_utf8");
  const std::string cmd = std::string(PULSEVS_BINARY) + " run " + PULSEVS_SOURCE_DIR +
                          "/assets/scenarios/paper.yaml --case 10,10,30 --out " + dir.string() +
                          "/$'o\\xff'";
  EXPECT_EQ(test::Shell("bash -c \"" + cmd + "\"", dir, &out, &err), 2);
  const std::string shown = dir.string() + "/o\\xFF";
  EXPECT_EQ(err, "pulsevs: error: argument 6 '" + shown + "': invalid UTF-8 byte 0xFF at offset " +
                     std::to_string(shown.size() - 4) + "; expected UTF-8 text\n");
  for (const auto& e : std::filesystem::directory_iterator(dir)) {
    EXPECT_EQ(e.path().string().rfind(dir.string() + "/cmd", 0), 0u) << e.path();  // ours only
  }
}

// The launcher re-executes itself once with glibc's huge-page tunable (tools/main.cc); the
// outputs are the same bytes with it, without it (PULSEVS_NO_HUGEPAGES=1) and with tunables
// of the user's own.
TEST(Launcher, HugePagesChangeNoOutput) {
  const auto dir = test::TempDir("launcher_thp");
  std::string out;
  std::vector<std::string> summaries;
  for (const char* env : {"", "PULSEVS_NO_HUGEPAGES=1 ", "GLIBC_TUNABLES=glibc.malloc.check=0 "}) {
    const std::string sub = (dir / ("run" + std::to_string(summaries.size()))).string();
    ASSERT_EQ(
        test::Shell(std::string(env) + PULSEVS_BINARY + " run " + PULSEVS_SOURCE_DIR +
                        "/assets/scenarios/paper.yaml --case 10,10,30 --no-timing --out " + sub,
                    dir, &out),
        0)
        << env;
    summaries.push_back(test::ReadFile(sub + "/summary.json"));
  }
  EXPECT_EQ(summaries[0], summaries[1]);
  EXPECT_EQ(summaries[0], summaries[2]);
}

}  // namespace
}  // namespace pulsevs
