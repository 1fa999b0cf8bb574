#include "studies/worker_pool.h"

#include <sys/mman.h>
#include <sys/prctl.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <chrono>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <exception>
#include <memory>
#include <mutex>
#include <new>
#include <stdexcept>

#include "core/error.h"
#include "renderer/renderer.h"

namespace pulsevs::studies {
namespace {

double Seconds(const timeval& t) {
  return static_cast<double>(t.tv_sec) + 1e-6 * static_cast<double>(t.tv_usec);
}

// The workers' shared state: the next job to take, counts, the first failure and each
// job's timing. In anonymous memory shared with the worker processes (MAP_SHARED) when
// there are several; the atomics are lock-free, so they are atomic across processes too.
struct WorkQueue {
  enum : int { kNone = 0, kInputError = 1, kOtherError = 2 };
  static_assert(std::atomic<std::size_t>::is_always_lock_free &&
                std::atomic<int>::is_always_lock_free);

  std::atomic<std::size_t> next{0};
  std::atomic<int> done{0};
  std::atomic<int> failed{kNone};  // the kind of the first failure
  std::size_t bytes = 0;
  char message[4096] = {};  // its message; read once every worker has ended

  static WorkQueue* Create(std::size_t jobs, bool shared, const std::string& name) {
    const std::size_t bytes = sizeof(WorkQueue) + jobs * sizeof(JobTiming);
    void* m = ::mmap(nullptr, bytes, PROT_READ | PROT_WRITE,
                     (shared ? MAP_SHARED : MAP_PRIVATE) | MAP_ANONYMOUS, -1, 0);
    if (m == MAP_FAILED) throw std::runtime_error(name + ": mmap of the work queue failed");
    WorkQueue* q = new (m) WorkQueue;
    q->bytes = bytes;
    for (std::size_t i = 0; i < jobs; ++i) new (q->timing() + i) JobTiming;
    return q;
  }
  static void Destroy(WorkQueue* q) {
    const std::size_t bytes = q->bytes;
    q->~WorkQueue();
    ::munmap(q, bytes);
  }
  JobTiming* timing() { return reinterpret_cast<JobTiming*>(this + 1); }
  void Fail(int kind, const std::string& what) {
    int none = kNone;
    if (!failed.compare_exchange_strong(none, kind)) return;  // the first one is reported
    std::snprintf(message, sizeof message, "%s", what.c_str());
  }
};
static_assert(sizeof(WorkQueue) % alignof(JobTiming) == 0);

double ProcessCpuSeconds() {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return Seconds(u.ru_utime) + Seconds(u.ru_stime);
}

double ThreadCpuSeconds() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

// What every worker runs: the jobs, the factory of a worker's job function, the options.
struct Work {
  std::size_t jobs = 0;
  const WorkerFactory* make_worker = nullptr;
  const WorkerPoolOptions* options = nullptr;
};

// One worker: takes jobs from the queue until none is left or a worker failed, recording
// each job's timing. A failure is recorded in the queue, never thrown.
void WorkOff(const Work& work, WorkQueue* q) {
  const JobFunction run = (*work.make_worker)();  // this worker's, until it returns
  try {
    for (;;) {
      if (q->failed.load() != 0) return;
      const std::size_t i = q->next.fetch_add(1);
      if (i >= work.jobs) return;
      const auto w0 = std::chrono::steady_clock::now();
      const double c0 = ThreadCpuSeconds();
      run(i);
      JobTiming& t = q->timing()[i];
      t.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - w0).count();
      t.cpu_s = ThreadCpuSeconds() - c0;
      t.ran = 1;
      const int n = q->done.fetch_add(1) + 1;
      if (work.options->on_done) work.options->on_done(n);
    }
  } catch (const InputError& e) {
    q->Fail(WorkQueue::kInputError, e.what());
  } catch (const std::exception& e) {
    q->Fail(WorkQueue::kOtherError, e.what());
  }
}

// CPU time and peak memory of the worker processes.
struct WorkerUsage {
  double cpu_s = 0.0;
  long peak_rss_kib = 0;
};

// Waits for worker `pid`; how it ended goes to the queue (a failure) and *usage.
void WaitWorker(pid_t pid, const WorkerPoolOptions& o, WorkQueue* q, WorkerUsage* usage) {
  int status = 0;
  rusage u{};
  pid_t got;
  while ((got = ::wait4(pid, &status, 0, &u)) < 0 && errno == EINTR) {
  }
  if (got < 0) {
    const int err = errno;
    q->Fail(WorkQueue::kOtherError, o.name + ": waiting for worker process " + std::to_string(pid) +
                                        " failed: " + std::strerror(err));
    return;
  }
  usage->cpu_s += Seconds(u.ru_utime) + Seconds(u.ru_stime);
  usage->peak_rss_kib = std::max(usage->peak_rss_kib, u.ru_maxrss);
  if (WIFSIGNALED(status)) {
    q->Fail(WorkQueue::kOtherError, o.name + ": worker process " + std::to_string(pid) +
                                        " was killed by signal " +
                                        std::to_string(WTERMSIG(status)) +
                                        (o.killed_note.empty() ? "" : "; " + o.killed_note));
  } else if (WEXITSTATUS(status) != 0 && q->failed.load() == 0) {
    q->Fail(WorkQueue::kOtherError, o.name + ": worker process " + std::to_string(pid) +
                                        " exited with status " +
                                        std::to_string(WEXITSTATUS(status)));
  }
}

// Runs `nworkers` forked worker processes (WorkOff) and waits for them all.
// Workers are processes, not threads: a driver may serialise the contexts of one process
// (llvmpipe rasterises all of a process's contexts through one queue, so two threads reached
// only 1.3x one), while processes share nothing but `q`. They fork with no EGL display
// initialised (a driver's threads do not survive fork()): a process that has rendered (a
// Python session that ran a scenario through images) first terminates its idle displays, and
// each worker initialises its own (renderer::ReleaseIdleDisplays); a live Renderer refuses.
WorkerUsage ForkWorkers(int nworkers, const Work& w, WorkQueue* q) {
  // No display starts (another thread making a Renderer) from here to the last fork().
  std::unique_lock<std::mutex> no_display_starts = renderer::HoldDisplayStarts();
  if (!renderer::ReleaseIdleDisplays()) {
    throw std::runtime_error(w.options->name + ": cannot fork " + std::to_string(nworkers) +
                             " workers while this process holds a live renderer (an EGL "
                             "context does not survive fork()): release it first, or run "
                             "with 1 worker");
  }
  std::fflush(nullptr);
  // Workers must stay waitable: an inherited SIG_IGN for SIGCHLD would have the kernel
  // reap them, hiding how they ended.
  struct sigaction old_chld {};
  struct sigaction dfl {};
  dfl.sa_handler = SIG_DFL;
  ::sigemptyset(&dfl.sa_mask);
  ::sigaction(SIGCHLD, &dfl, &old_chld);
  const pid_t parent = ::getpid();
  std::vector<pid_t> pids;
  for (int k = 0; k < nworkers; ++k) {
    const pid_t pid = ::fork();
    if (pid < 0) {
      const int err = errno;
      q->Fail(WorkQueue::kOtherError, w.options->name + ": fork failed: " + std::strerror(err));
      break;
    }
    if (pid == 0) {
      ::prctl(PR_SET_PDEATHSIG, SIGTERM);  // do not outlive a killed parent
      if (::getppid() != parent) ::_exit(1);
      no_display_starts.unlock();  // (this thread's copy of the lock: the child's own)
      // One core per worker, set in the child (one thread: no other reads the environment).
      if (w.options->one_core_per_worker && std::getenv("LP_NUM_THREADS") == nullptr) {
        ::setenv("LP_NUM_THREADS", "0", /*overwrite=*/1);
      }
      WorkOff(w, q);
      std::fflush(nullptr);
      ::_exit(0);  // no atexit handlers or destructors of the parent's state
    }
    pids.push_back(pid);
  }
  no_display_starts.unlock();  // this process may render again while the workers run
  WorkerUsage usage;
  for (const pid_t pid : pids) WaitWorker(pid, *w.options, q, &usage);
  ::sigaction(SIGCHLD, &old_chld, nullptr);
  return usage;
}

// The first failure of a worker, thrown as the kind it was.
void ThrowIfFailed(const WorkQueue& q, const std::string& name) {
  const int failure = q.failed.load();
  if (failure == 0) return;
  // (Empty if the failing worker died between claiming the failure and writing it.)
  const std::string message =
      q.message[0] != '\0' ? std::string(q.message) : name + ": a worker failed without a message";
  if (failure == WorkQueue::kInputError) throw InputError(message);
  throw std::runtime_error(message);
}

}  // namespace

namespace {

// A pool of 1 in this process is one core too: LP_NUM_THREADS=0 while it runs, unless the
// user set it, then unset, and the display its worker started under it released (when idle),
// so that this process's later renders (a Python session's) rasterise on every core again.
// (Setting the environment races only with another thread reading it during the call: the
// CLI has none; glibc never frees an environment it replaced.)
class OneCoreHere {
 public:
  explicit OneCoreHere(bool on) : set_(on && std::getenv("LP_NUM_THREADS") == nullptr) {
    if (set_) ::setenv("LP_NUM_THREADS", "0", /*overwrite=*/1);
  }
  ~OneCoreHere() {
    if (!set_) return;
    ::unsetenv("LP_NUM_THREADS");
    renderer::ReleaseIdleDisplays();
  }
  OneCoreHere(const OneCoreHere&) = delete;
  OneCoreHere& operator=(const OneCoreHere&) = delete;

 private:
  bool set_;
};

}  // namespace

WorkerPoolReport RunWorkerPool(std::size_t jobs, const WorkerFactory& make_worker,
                               const WorkerPoolOptions& o) {
  const std::unique_ptr<WorkQueue, void (*)(WorkQueue*)> q(
      WorkQueue::Create(jobs, /*shared=*/o.workers > 1, o.name), &WorkQueue::Destroy);
  const Work w{jobs, &make_worker, &o};
  const double cpu0 = ProcessCpuSeconds();
  const auto t0 = std::chrono::steady_clock::now();
  WorkerUsage workers;
  if (o.workers <= 1) {
    const OneCoreHere one_core(o.one_core_per_worker);
    WorkOff(w, q.get());
  } else {
    workers = ForkWorkers(o.workers, w, q.get());
  }
  WorkerPoolReport rep;
  rep.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  rep.cpu_s = ProcessCpuSeconds() - cpu0 + workers.cpu_s;
  rep.done = q->done.load();
  ThrowIfFailed(*q, o.name);
  rep.worker_peak_rss_kib = workers.peak_rss_kib;
  rep.timings.assign(q->timing(), q->timing() + jobs);
  return rep;
}

long PeakRssKib() {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return u.ru_maxrss;
}

}  // namespace pulsevs::studies
