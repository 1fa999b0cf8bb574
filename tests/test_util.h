#pragma once
// Small helpers shared by the test suites.
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <functional>
#include <set>
#include <sstream>
#include <string>
#include <utility>

#include "core/error.h"

namespace pulsevs::test {

// The message of the InputError that f() throws, or "" if it throws none.
inline std::string ErrorOf(const std::function<void()>& f) {
  try {
    f();
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

// The whole file as bytes ("" if it cannot be read).
inline std::string ReadFile(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream os;
  os << in.rdbuf();
  return os.str();
}

// Removes the folder `dir()` names when the test program ends (a gtest environment's
// TearDown): `const auto* const kCleanUp = test::RemoveAtEnd([] { return Dir(); });`.
inline const ::testing::Environment* RemoveAtEnd(std::function<std::filesystem::path()> dir) {
  class CleanUp : public ::testing::Environment {
   public:
    explicit CleanUp(std::function<std::filesystem::path()> d) : dir_(std::move(d)) {}
    void TearDown() override {
      std::error_code ec;
      std::filesystem::remove_all(dir_(), ec);
    }

   private:
    std::function<std::filesystem::path()> dir_;
  };
  return ::testing::AddGlobalTestEnvironment(new CleanUp(std::move(dir)));
}

// This process's scratch folder for `suite`, created on first use. Per process because
// ctest runs the tests of one file as parallel processes.
inline std::filesystem::path TempDir(const std::string& suite) {
  std::string name = "pulsevs_";
  name += suite;
  name += '_';
  name += std::to_string(::getpid());
  const std::filesystem::path d = std::filesystem::temp_directory_path() / name;
  // The first use in this process clears what a finished process of the same pid left there
  // (a reused pid found its sweep folders "not empty").
  static std::set<std::string> made;
  if (made.insert(name).second) std::filesystem::remove_all(d);
  std::filesystem::create_directories(d);
  return d;
}

// Writes `text` to dir/name; returns the path.
inline std::string WriteFile(const std::filesystem::path& dir, const std::string& name,
                             const std::string& text) {
  const std::filesystem::path p = dir / name;
  std::ofstream(p) << text;
  return p.string();
}

// Runs a shell command line with stdout (and stderr, unless `err` takes it) redirected to
// files in `dir`; returns the exit status (128 if it did not exit) and the texts in *out
// and *err.
inline int Shell(const std::string& line, const std::filesystem::path& dir,
                 std::string* out = nullptr, std::string* err = nullptr) {
  static int n = 0;
  std::string name = "cmd";
  name += std::to_string(++n);
  const std::string base = (dir / name).string();
  std::string cmd = line;
  cmd += " > ";
  cmd += base;
  cmd += ".out";
  if (err != nullptr) {
    cmd += " 2> ";
    cmd += base;
    cmd += ".err";
  } else {
    cmd += " 2>&1";
  }
  const int rc = std::system(cmd.c_str());
  if (out) *out = ReadFile(base + ".out");
  if (err) *err = ReadFile(base + ".err");
  return WIFEXITED(rc) ? WEXITSTATUS(rc) : 128;
}

}  // namespace pulsevs::test
