// The worker pool (studies/worker_pool.h) in a process that has rendered: forked workers
// render the same images as this process (its idle EGL displays are terminated before the
// fork, renderer::ReleaseIdleDisplays), this process renders again afterwards, a renderer
// kept between uses is released by its keeper first, and a live Renderer refuses more than 1
// worker instead of forking children that would hang on Mesa's threads.
#include "studies/worker_pool.h"

#include <gtest/gtest.h>
#include <sys/mman.h>
#include <unistd.h>

#include <cstdint>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include "core/image.h"
#include "core/pose.h"
#include "io/target_io.h"
#include "renderer/renderer.h"
#include "sim/still_image.h"

namespace pulsevs::studies {
namespace {

constexpr std::size_t kJobs = 4;

// FNV-1a of an image's pixels.
std::uint64_t Hash(const Image8& im) {
  std::uint64_t h = 1469598103934665603ull;
  for (std::uint8_t v : im.data) h = (h ^ v) * 1099511628211ull;
  return h;
}

// A textured target (sampled through LLVM-compiled shaders on llvmpipe's rasteriser threads)
// at a pose that depends on the job.
class Scene {
 public:
  Scene() : asset_(io::LoadTarget("checkerboard", std::string(PULSEVS_SOURCE_DIR) + "/assets")) {
    sim::LoadAsset(asset_, &renderer_);
  }
  std::uint64_t Render(std::size_t job) {
    const Pose X_CT(RotationFromThetaU(Eigen::Vector3d(0.1 * job, -0.05, 0.2)),
                    Eigen::Vector3d(0.003 * job, -0.002, 0.6));
    renderer_.Render(X_CT, PinholeCamera(), &image_);
    return Hash(image_);
  }

 private:
  io::TargetAsset asset_;
  renderer::Renderer renderer_;
  Image8 image_;
};

std::vector<std::uint64_t> RenderHere() {
  Scene s;
  std::vector<std::uint64_t> h;
  for (std::size_t i = 0; i < kJobs; ++i) h.push_back(s.Render(i));
  return h;
}

// The jobs' hashes, rendered by `workers` forked workers into memory shared with them.
std::vector<std::uint64_t> RenderInPool(int workers) {
  void* m = ::mmap(nullptr, kJobs * sizeof(std::uint64_t), PROT_READ | PROT_WRITE,
                   MAP_SHARED | MAP_ANONYMOUS, -1, 0);
  EXPECT_NE(m, MAP_FAILED);
  auto* shared = static_cast<std::uint64_t*>(m);
  WorkerPoolOptions o;
  o.workers = workers;
  o.name = "test";
  const WorkerPoolReport r = RunWorkerPool(
      kJobs,
      [shared] {
        ::alarm(60);  // a worker that hangs on the parent's driver state fails, not the suite
        auto scene = std::make_shared<Scene>();
        return [scene, shared](std::size_t i) { shared[i] = scene->Render(i); };
      },
      o);
  EXPECT_EQ(r.done, static_cast<int>(kJobs));
  std::vector<std::uint64_t> h(shared, shared + kJobs);
  ::munmap(m, kJobs * sizeof(std::uint64_t));
  return h;
}

TEST(WorkerPoolTest, ForkedWorkersRenderInAProcessThatHasRendered) {
  const std::vector<std::uint64_t> here = RenderHere();  // EGL initialised here
  ASSERT_TRUE(renderer::AnyDisplayInitialized());
  EXPECT_EQ(RenderInPool(2), here);
  EXPECT_FALSE(renderer::AnyDisplayInitialized());  // terminated before the fork
  EXPECT_EQ(RenderHere(), here);                    // and initialised again here
  EXPECT_EQ(RenderInPool(2), here);
}

TEST(WorkerPoolTest, AKeptRendererIsReleasedByItsKeeperBeforeTheFork) {
  static std::unique_ptr<Scene> kept;  // a process-wide cache of a renderer between uses
  kept = std::make_unique<Scene>();
  renderer::RegisterIdleRelease([] { kept.reset(); });
  const std::vector<std::uint64_t> here = RenderHere();
  EXPECT_EQ(RenderInPool(2), here);
  EXPECT_EQ(kept, nullptr);
}

TEST(WorkerPoolTest, ALiveRendererRefusesForkedWorkersButRunsInThisProcess) {
  Scene live;
  std::string e;
  try {
    RenderInPool(2);
  } catch (const std::runtime_error& x) {
    e = x.what();
  }
  EXPECT_NE(e.find("test: cannot fork 2 workers while this process holds a live renderer"),
            std::string::npos)
      << e;
  EXPECT_TRUE(renderer::AnyDisplayInitialized());
  EXPECT_EQ(RenderInPool(1), RenderHere());
}

}  // namespace
}  // namespace pulsevs::studies
