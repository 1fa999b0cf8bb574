// `pulsevs render`: one image of a target at a pose, as PNG (optionally with the analytic
// projections drawn over it), and `pulsevs bench render`: the per-frame cost.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "control/experiment.h"
#include "core/error.h"
#include "renderer/projection.h"
#include "renderer/renderer.h"
#include "tools/commands.h"
#include "tools/io/camera_io.h"
#include "tools/io/png_io.h"
#include "tools/io/target_io.h"
#include "tools/stats.h"

namespace pulsevs::tools {
namespace {

struct RenderArgs {
  std::string target = "paper-dots";
  std::string camera;
  std::vector<double> pose;      // tx,ty,tz,rx,ry,rz: X_CT, m and θu rad
  std::vector<double> paper_case;  // φ_XF,φ_YF,φ_Z degrees
  double depth = 0.5;
  std::string platform = "auto";
  double near_m = 0.01, far_m = 100.0;
  int background = 0;
  std::optional<double> lod_bias;  // default: the target's own (target.yaml lod_bias)
  renderer::ImageFormation formation;
  bool overlay = false;
  std::string out;
  int frames = 300, warmup = 20;
};

void AddCommonOptions(CLI::App* c, RenderArgs* a) {
  c->add_option("--target", a->target,
                "Target name under assets/targets, or a folder holding target.yaml")
      ->capture_default_str();
  c->add_option("--camera", a->camera,
                "Camera YAML (camera_info layout); default assets/cameras/default-640x480.yaml");
  c->add_option("--platform", a->platform, "EGL platform: auto, surfaceless or device")
      ->capture_default_str();
  c->add_option("--near", a->near_m, "Near clipping plane, m")->capture_default_str();
  c->add_option("--far", a->far_m, "Far clipping plane, m")->capture_default_str();
  c->add_option("--background", a->background, "Gray level around the target, 0..255")
      ->capture_default_str();
  c->add_option("--lod-bias", a->lod_bias,
                "Texture level-of-detail bias (mip levels); default: the target's lod_bias");
  c->add_option("--noise", a->formation.noise_sigma,
                "Additive Gaussian noise sigma, gray levels (0 = off)");
  c->add_option("--blur", a->formation.blur_sigma_px, "Defocus blur sigma, px (0 = off)");
  c->add_option("--exposure", a->formation.exposure, "Exposure gain (1 = off)");
  c->add_option("--contrast", a->formation.contrast, "Contrast about mid-gray (1 = off)");
  c->add_option("--msaa", a->formation.msaa_samples, "MSAA samples: 0 (off), 2, 4, 8");
  c->add_option("--seed", a->formation.seed, "Noise seed")->capture_default_str();
}

std::string CameraPath(const RenderArgs& a) {
  return a.camera.empty() ? io::AssetsRoot() + "/cameras/default-640x480.yaml" : a.camera;
}

renderer::RendererOptions MakeOptions(const RenderArgs& a) {
  renderer::RendererOptions o;
  o.platform = renderer::ParseEglPlatform(a.platform);
  o.near_m = a.near_m;
  o.far_m = a.far_m;
  o.background_gray = a.background;
  o.formation = a.formation;
  const std::string problem = o.Validate();
  if (!problem.empty()) throw InputError(problem);
  return o;
}

// X_CT for the paper scenario's initial pose of case (φ_XF, φ_YF, φ_Z) (degrees):
// X_C0T = X_C*C0⁻¹ · X_C*T with X_C*T = (I, (0, 0, D)).
Pose PaperCasePose(const std::vector<double>& deg, double depth) {
  const Pose X_CsC0 = control::PaperInitialPose({deg[0], deg[1], deg[2]}, depth);
  return X_CsC0.inverse() * Pose(Eigen::Matrix3d::Identity(), Eigen::Vector3d(0.0, 0.0, depth));
}

Pose PoseFromArgs(const RenderArgs& a) {
  if (!a.pose.empty() && !a.paper_case.empty()) {
    throw InputError("--pose and --case are exclusive: give one");
  }
  if (!a.paper_case.empty()) {
    if (a.paper_case.size() != 3) {
      throw InputError("--case: expected PHI_XF,PHI_YF,PHI_Z in degrees");
    }
    if (!(a.depth > 0.0)) throw InputError("--depth: expected a positive distance in m");
    return PaperCasePose(a.paper_case, a.depth);
  }
  if (a.pose.size() != 6) {
    throw InputError("--pose: expected tx,ty,tz,rx,ry,rz (m, theta-u rad), got " +
                     std::to_string(a.pose.size()) + " values");
  }
  for (double v : a.pose) {
    if (!std::isfinite(v)) throw InputError("--pose: values must be finite");
  }
  return Pose::FromTranslationThetaU(Eigen::Vector3d(a.pose[0], a.pose[1], a.pose[2]),
                                     Eigen::Vector3d(a.pose[3], a.pose[4], a.pose[5]));
}

// --- overlay -------------------------------------------------------------------------
struct Rgb {
  std::uint8_t r, g, b;
};

void Put(Image8* img, double u, double v, Rgb c) {
  const int x = static_cast<int>(std::lround(u)), y = static_cast<int>(std::lround(v));
  if (x < 0 || y < 0 || x >= img->width || y >= img->height) return;
  std::uint8_t* p = img->row(y) + 3 * x;
  p[0] = c.r;
  p[1] = c.g;
  p[2] = c.b;
}

void Line(Image8* img, const Eigen::Vector2d& a, const Eigen::Vector2d& b, Rgb c) {
  const int n = std::clamp(static_cast<int>(std::ceil((b - a).norm() * 2.0)), 1, 100000);
  for (int k = 0; k <= n; ++k) {
    const Eigen::Vector2d p = a + (b - a) * (static_cast<double>(k) / n);
    Put(img, p.x(), p.y(), c);
  }
}

void Cross(Image8* img, const Eigen::Vector2d& p, double half, Rgb c) {
  Line(img, p - Eigen::Vector2d(half, 0), p + Eigen::Vector2d(half, 0), c);
  Line(img, p - Eigen::Vector2d(0, half), p + Eigen::Vector2d(0, half), c);
}

// Analytic overlay: plate outline (cyan), disc ellipses (green; markers yellow) with their
// ellipse centres (green +), projected feature points (red x-cross, corners as +).
Image8 Overlay(const Image8& gray, const io::TargetAsset& asset, const Pose& X_CT,
               const PinholeCamera& cam) {
  Image8 rgb;
  rgb.Resize(gray.width, gray.height, 3);
  for (size_t i = 0; i < gray.data.size(); ++i) {
    rgb.data[3 * i] = rgb.data[3 * i + 1] = rgb.data[3 * i + 2] = gray.data[i];
  }
  const PlanarTarget& t = asset.target;
  auto front = [&](const Eigen::Vector3d& p_T) { return (X_CT * p_T).z() > 1e-6; };
  const double hw = 0.5 * t.plate_width_m, hh = 0.5 * t.plate_height_m;
  const Eigen::Vector3d corners[4] = {{-hw, -hh, 0}, {hw, -hh, 0}, {hw, hh, 0}, {-hw, hh, 0}};
  for (int k = 0; k < 4; ++k) {
    const Eigen::Vector3d& a = corners[k];
    const Eigen::Vector3d& b = corners[(k + 1) % 4];
    if (front(a) && front(b)) {
      Line(&rgb, renderer::ProjectToPixel(X_CT, cam, a), renderer::ProjectToPixel(X_CT, cam, b),
           {0, 255, 255});
    }
  }
  auto draw = [&](const TargetFeature& f, Rgb ellipse_colour) {
    if (!front(f.p_TF_T)) return;
    const Eigen::Vector2d p = renderer::ProjectToPixel(X_CT, cam, f.p_TF_T);
    if (f.kind == FeatureKind::kDisc) {
      const renderer::ImageEllipse e = renderer::ImageOfCircle(X_CT, cam, f.p_TF_T, f.radius_m);
      if (e.valid) {
        const double c = std::cos(e.angle_rad), s = std::sin(e.angle_rad);
        const int n = std::clamp(static_cast<int>(8 * e.axes.x()), 32, 20000);
        for (int k = 0; k < n; ++k) {
          const double th = 2.0 * M_PI * k / n;
          const double x = e.axes.x() * std::cos(th), y = e.axes.y() * std::sin(th);
          Put(&rgb, e.centre.x() + c * x - s * y, e.centre.y() + s * x + c * y, ellipse_colour);
        }
        Cross(&rgb, e.centre, 3, ellipse_colour);
      }
      const Eigen::Vector2d d1(2, 2), d2(2, -2);
      Line(&rgb, p - d1, p + d1, {255, 0, 0});
      Line(&rgb, p - d2, p + d2, {255, 0, 0});
    } else {
      Cross(&rgb, p, 4, {255, 0, 0});
    }
  };
  for (const TargetFeature& f : t.features) draw(f, {0, 255, 0});
  for (const TargetFeature& f : t.markers) draw(f, {255, 255, 0});
  return rgb;
}

void RunRender(const RenderArgs& a) {
  if (a.out.empty()) throw InputError("--out: expected an output PNG path");
  const io::TargetAsset asset = io::LoadTarget(a.target);
  const PinholeCamera cam = io::LoadCamera(CameraPath(a));
  const Pose X_CT = PoseFromArgs(a);
  renderer::Renderer r(MakeOptions(a));
  r.LoadTarget(asset.mesh_path, asset.texture_path, a.lod_bias.value_or(asset.lod_bias));
  Image8 img;
  r.Render(X_CT, cam, &img);
  io::WritePng(a.out, a.overlay ? Overlay(img, asset, X_CT, cam) : img);
  nlohmann::ordered_json j;
  j["out"] = a.out;
  j["target"] = asset.target.name;
  j["width"] = img.width;
  j["height"] = img.height;
  j["platform"] = r.info().platform;
  j["gl_renderer"] = r.info().gl_renderer;
  std::printf("%s\n", j.dump().c_str());
}

void RunBenchRender(const RenderArgs& a) {
  if (a.frames < 1) throw InputError("--frames: expected at least 1");
  if (a.warmup < 0) throw InputError("--warmup: expected >= 0");
  const io::TargetAsset asset = io::LoadTarget(a.target);
  const PinholeCamera cam = io::LoadCamera(CameraPath(a));
  Pose X_CT;
  if (!a.pose.empty() || !a.paper_case.empty()) {
    X_CT = PoseFromArgs(a);
  } else {
    // Default scene: fronto-parallel, at the distance where the plate covers half the frame.
    const double area = asset.target.plate_width_m * asset.target.plate_height_m;
    const double z = std::sqrt(cam.fx * cam.fy * area / (0.5 * cam.width * cam.height));
    X_CT = Pose(Eigen::Matrix3d::Identity(), Eigen::Vector3d(0, 0, z));
  }
  using Clock = std::chrono::steady_clock;
  auto ms = [](Clock::duration d) { return std::chrono::duration<double, std::milli>(d).count(); };
  const auto t0 = Clock::now();
  renderer::Renderer r(MakeOptions(a));
  const auto t1 = Clock::now();
  r.LoadTarget(asset.mesh_path, asset.texture_path, a.lod_bias.value_or(asset.lod_bias));
  const auto t2 = Clock::now();
  Image8 img;
  for (int i = 0; i < a.warmup; ++i) r.Render(X_CT, cam, &img);
  std::vector<double> times;
  times.reserve(a.frames);
  for (int i = 0; i < a.frames; ++i) {
    const auto s = Clock::now();
    r.Render(X_CT, cam, &img);
    times.push_back(ms(Clock::now() - s));
  }
  // Fraction of the frame covered by the plate (its projected quad, unclipped).
  const double hw = 0.5 * asset.target.plate_width_m, hh = 0.5 * asset.target.plate_height_m;
  const Eigen::Vector3d q[4] = {{-hw, -hh, 0}, {hw, -hh, 0}, {hw, hh, 0}, {-hw, hh, 0}};
  double area2 = 0.0;
  for (int k = 0; k < 4; ++k) {
    const Eigen::Vector2d p = renderer::ProjectToPixel(X_CT, cam, q[k]);
    const Eigen::Vector2d n = renderer::ProjectToPixel(X_CT, cam, q[(k + 1) % 4]);
    area2 += p.x() * n.y() - n.x() * p.y();
  }
  double sum = 0.0;
  for (double t : times) sum += t;
  nlohmann::ordered_json j;
  j["frames"] = a.frames;
  j["median_ms"] = Percentile(times, 0.5);
  j["p90_ms"] = Percentile(times, 0.9);
  j["mean_ms"] = sum / times.size();
  j["min_ms"] = *std::min_element(times.begin(), times.end());
  j["width"] = cam.width;
  j["height"] = cam.height;
  j["target"] = asset.target.name;
  j["plate_fraction"] = std::abs(0.5 * area2) / (static_cast<double>(cam.width) * cam.height);
  j["msaa"] = a.formation.msaa_samples;
  j["post_process"] = a.formation.PostProcess();
  j["context_ms"] = ms(t1 - t0);
  j["load_ms"] = ms(t2 - t1);
  j["platform"] = r.info().platform;
  j["gl_vendor"] = r.info().gl_vendor;
  j["gl_renderer"] = r.info().gl_renderer;
  j["gl_version"] = r.info().gl_version;
  std::printf("%s\n", j.dump().c_str());
}

void AddPoseOptions(CLI::App* c, RenderArgs* a) {
  c->add_option("--pose", a->pose, "X_CT as tx,ty,tz,rx,ry,rz (m, theta-u rad)")
      ->delimiter(',')
      ->expected(6);
  c->add_option("--case", a->paper_case,
                "Paper initial pose PHI_XF,PHI_YF,PHI_Z (degrees), target at --depth")
      ->delimiter(',')
      ->expected(3);
  c->add_option("--depth", a->depth, "Desired depth D for --case, m")->capture_default_str();
}

}  // namespace

void RegisterRenderCommand(CLI::App& app) {
  auto a = std::make_shared<RenderArgs>();
  CLI::App* c = app.add_subcommand(
      "render", "Render a target at a pose (X_CT) or a paper case to a PNG (headless EGL)");
  AddCommonOptions(c, a.get());
  AddPoseOptions(c, a.get());
  c->add_flag("--overlay", a->overlay,
              "Draw the analytic projections (plate, ellipses and their centres, points)");
  c->add_option("--out", a->out, "Output PNG")->required();
  c->callback([a] { RunRender(*a); });
}

void RegisterBenchRenderCommand(CLI::App& app) {
  auto a = std::make_shared<RenderArgs>();
  CLI::App* c = BenchCommand(app)->add_subcommand(
      "render", "Per-frame render + readback time; prints frames, median_ms, p90_ms, ...");
  AddCommonOptions(c, a.get());
  AddPoseOptions(c, a.get());
  c->add_option("--frames", a->frames, "Timed frames")->capture_default_str();
  c->add_option("--warmup", a->warmup, "Untimed frames first")->capture_default_str();
  c->callback([a] { RunBenchRender(*a); });
}

}  // namespace pulsevs::tools
