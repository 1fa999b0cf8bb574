// The pulsevs launcher. `pulsevs --help` is answered from the command table alone; every
// other invocation loads the engine (lib/libpulsevs_cli.so beside bin/, with OpenCV, Ceres,
// assimp, EGL and MuJoCo behind it) and hands it argv. Loading those libraries is most of a
// process's start-up, so a help request (or a shell completion, a wrapper probing the
// binary) does not pay for it.
// Exit status: 0 success, 1 runtime failure, 2 usage or input error.
#include <dlfcn.h>
#include <unistd.h>

#include <cstdio>
#include <cstring>
#include <string>

#include "tools/commands.h"

namespace {

bool IsTopLevelHelp(int argc, char** argv) {
  return argc == 2 && (std::strcmp(argv[1], "--help") == 0 || std::strcmp(argv[1], "-h") == 0);
}

// <folder of this executable>/../lib/libpulsevs_cli.so
std::string EnginePath() {
  char self[4096];
  const ssize_t n = readlink("/proc/self/exe", self, sizeof self - 1);
  if (n <= 0) return "libpulsevs_cli.so";
  std::string dir(self, static_cast<std::size_t>(n));
  dir.erase(dir.find_last_of('/'));
  return dir + "/../lib/libpulsevs_cli.so";
}

}  // namespace

int main(int argc, char** argv) {
  if (IsTopLevelHelp(argc, argv)) {
    CLI::App app{pulsevs::tools::kAppDescription};
    pulsevs::tools::AddTopLevel(app);
    app.name(argv[0]);
    std::fputs(app.help().c_str(), stdout);
    return 0;
  }
  const std::string path = EnginePath();
  void* engine = dlopen(path.c_str(), RTLD_NOW | RTLD_LOCAL);
  if (engine == nullptr) {
    std::fprintf(stderr, "pulsevs: failure: cannot load the engine %s: %s\n", path.c_str(),
                 dlerror());
    return 1;
  }
  using Main = int (*)(int, char**);
  const auto run = reinterpret_cast<Main>(dlsym(engine, "pulsevs_cli_main"));
  if (run == nullptr) {
    std::fprintf(stderr, "pulsevs: failure: %s has no pulsevs_cli_main\n", path.c_str());
    return 1;
  }
  return run(argc, argv);
}
