// io/process.h: helper programs run from an argument vector, never through a shell.
#include "io/process.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <string>

#include "tests/test_util.h"

namespace pulsevs::io {
namespace {

namespace fs = std::filesystem;

TEST(RunProgram, ReportsTheExitStatus) {
  EXPECT_EQ(RunProgram({"/bin/true"}).exit_status, 0);
  const ProgramResult f = RunProgram({"/bin/false"});
  EXPECT_EQ(f.exit_status, 1);
  EXPECT_EQ(f.Describe(), "exit status 1");
  const ProgramResult k = RunProgram({"/bin/sh", "-c", "kill -9 $$"});
  EXPECT_EQ(k.signal, 9);
  EXPECT_EQ(k.Describe(), "killed by signal 9");
}

TEST(RunProgram, ArgumentsAreNeverShellCode) {
  const fs::path d = test::TempDir("process_test");
  const std::string hostile = (d / "D'; touch INJECTED; echo '").string();
  fs::remove(hostile);
  fs::remove(d / "INJECTED");
  EXPECT_EQ(RunProgram({"/usr/bin/touch", hostile}).exit_status, 0);
  EXPECT_TRUE(fs::exists(hostile));          // one file, named literally
  EXPECT_FALSE(fs::exists(d / "INJECTED"));  // and no command was run
  EXPECT_FALSE(fs::exists("INJECTED"));
}

TEST(RunProgram, AProgramThatCannotStartIsAnInputError) {
  EXPECT_NE(test::ErrorOf([] {
              RunProgram({"/nonexistent/python3", "x"});
            }).find("/nonexistent/python3: cannot run"),
            std::string::npos);
  EXPECT_NE(test::ErrorOf([] { RunProgram({}); }), "");
}

}  // namespace
}  // namespace pulsevs::io
