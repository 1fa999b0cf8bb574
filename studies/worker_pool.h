#pragma once
// A pool of workers for independent jobs: this process, or forked worker processes that
// take the jobs from a queue in anonymous shared memory (MAP_SHARED), with each job's wall
// and CPU time, the workers' CPU time and peak memory, and the first failure of any worker
// thrown once all have ended. It knows nothing of what a job is: jobs are 0 to n - 1.
#include <cstddef>
#include <functional>
#include <string>
#include <vector>

namespace pulsevs::studies {

// Runs job `job` (0 to n - 1). Throwing fails the pool: the workers take no more jobs, and
// the first failure is thrown by RunWorkerPool (an InputError as an InputError, anything
// else as a std::runtime_error with its message).
using JobFunction = std::function<void(std::size_t job)>;
// Makes one worker's JobFunction, in that worker (its own process, if forked), before its
// first job; the function, and what it holds (a cache reused between the worker's jobs),
// lives until the worker has no more jobs.
using WorkerFactory = std::function<JobFunction()>;

struct WorkerPoolOptions {
  int workers = 1;            // 1: this process; more: that many forked processes
  std::string name = "pool";  // the messages' prefix ("sweep: fork failed: ...")
  // Appended to the message about a worker killed by a signal ("; <killed_note>").
  std::string killed_note;
  // A forked worker is one core: llvmpipe rasterises on the worker's own thread instead of
  // spawning a rasteriser thread per core of the machine (which, in N workers on an N-core
  // node, oversubscribes the cores): LP_NUM_THREADS=0 in each forked worker, or in this
  // process while a pool of 1 runs here, unless the user set it (Mesa reads it when a display
  // is initialised, in the worker). The images do not depend on it
  // (tests/sweep_test.cc compares a sweep run with LP_NUM_THREADS=2).
  bool one_core_per_worker = false;
  // Called in the worker after each finished job with the number of jobs finished by all
  // workers (optional).
  std::function<void(int done)> on_done;
};

// One job's timing, measured in the worker that ran it.
struct JobTiming {
  double wall_s = 0.0, cpu_s = 0.0;  // cpu: the worker thread's
  int ran = 0;                       // 1 if the job finished
};

struct WorkerPoolReport {
  int done = 0;  // jobs finished
  double wall_s = 0.0;
  double cpu_s = 0.0;              // of this process and its workers, user + system
  long worker_peak_rss_kib = 0;    // of the largest forked worker (0 if none was forked)
  std::vector<JobTiming> timings;  // per job, in job order
};

// Runs jobs 0 to n - 1, each at most once, on o.workers workers, and waits for them all.
// Throws the first failure (of a job, of fork(2) or of a worker process that died). Forked
// workers may render in a process that has rendered before: its idle EGL displays are
// terminated first; with a Renderer alive in this process, more than 1 worker throws
// std::runtime_error, running nothing.
WorkerPoolReport RunWorkerPool(std::size_t jobs, const WorkerFactory& make_worker,
                               const WorkerPoolOptions& o);

// The peak resident memory of this process so far, in KiB.
long PeakRssKib();

}  // namespace pulsevs::studies
