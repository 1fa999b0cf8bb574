// The pulsevs launcher. `pulsevs --help` is answered from the command table alone; every
// other invocation loads the engine (lib/libpulsevs_cli.so beside bin/, with OpenCV, Ceres,
// assimp, EGL and MuJoCo behind it) and hands it argv. Loading those libraries is most of a
// process's start-up, so a help request (or a shell completion, a wrapper probing the
// binary) does not pay for it.
// Exit status: 0 success, 1 runtime failure, 2 usage or input error.
#include <dlfcn.h>
#include <unistd.h>

#include <chrono>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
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

// Fresh memory is expensive to fault in on the virtual machines this runs on (a 4 KiB page
// fault costs ~15 µs: 16 MiB, assimp's OBJ read buffer, takes 65 ms), and glibc's malloc
// asks for transparent huge pages only when the tunable glibc.malloc.hugetlb=1 is set, which
// glibc reads at process start. So the launcher re-executes itself once with it added
// (about 1 ms); PULSEVS_NO_HUGEPAGES=1, or a GLIBC_TUNABLES that already names hugetlb,
// leaves the process as it is. Outputs do not depend on it.
void ReexecWithHugePages(char** argv, std::int64_t launched_ns) {
  const char* off = std::getenv("PULSEVS_NO_HUGEPAGES");
  if (off != nullptr && std::string(off) == "1") return;
  const char* tunables = std::getenv("GLIBC_TUNABLES");
  std::string t = tunables ? tunables : "";
  if (t.find("glibc.malloc.hugetlb") != std::string::npos) return;
  t += std::string(t.empty() ? "" : ":") + "glibc.malloc.hugetlb=1";
  if (setenv("GLIBC_TUNABLES", t.c_str(), 1) != 0) return;
  setenv("PULSEVS_LAUNCHED_NS", std::to_string(launched_ns).c_str(), 1);  // the first start
  execv("/proc/self/exe", argv);  // returns only on failure: go on as we are
  unsetenv("PULSEVS_LAUNCHED_NS");
  if (tunables != nullptr) {
    setenv("GLIBC_TUNABLES", tunables, 1);
  } else {
    unsetenv("GLIBC_TUNABLES");
  }
}

}  // namespace

// steady_clock ns when this process was first started: now, or what the first exec said.
std::int64_t LaunchedNs() {
  std::int64_t ns = std::chrono::duration_cast<std::chrono::nanoseconds>(
                        std::chrono::steady_clock::now().time_since_epoch())
                        .count();
  if (const char* e = std::getenv("PULSEVS_LAUNCHED_NS")) {
    const long long given = std::strtoll(e, nullptr, 10);
    if (given > 0 && given <= ns) ns = given;
    unsetenv("PULSEVS_LAUNCHED_NS");  // not for the processes this one starts
  }
  return ns;
}

int main(int argc, char** argv) {
  const std::int64_t launched_ns = LaunchedNs();
  if (IsTopLevelHelp(argc, argv)) {
    CLI::App app{pulsevs::tools::kAppDescription};
    pulsevs::tools::AddTopLevel(app);
    app.name(argv[0]);
    std::fputs(app.help().c_str(), stdout);
    return 0;
  }
  ReexecWithHugePages(argv, launched_ns);
  const std::string path = EnginePath();
  // Lazy binding: functions of the engine's ~50 libraries are resolved at their first call,
  // not all at load (about 5 ms of start-up).
  void* engine = dlopen(path.c_str(), RTLD_LAZY | RTLD_LOCAL);
  if (engine == nullptr) {
    std::fprintf(stderr, "pulsevs: failure: cannot load the engine %s: %s\n", path.c_str(),
                 dlerror());
    return 1;
  }
  using SetLaunch = void (*)(std::int64_t);
  if (const auto set = reinterpret_cast<SetLaunch>(dlsym(engine, "pulsevs_cli_set_launch_ns"))) {
    set(launched_ns);
  }
  using Main = int (*)(int, char**);
  const auto run = reinterpret_cast<Main>(dlsym(engine, "pulsevs_cli_main"));
  if (run == nullptr) {
    std::fprintf(stderr, "pulsevs: failure: %s has no pulsevs_cli_main\n", path.c_str());
    return 1;
  }
  return run(argc, argv);
}
