// `pulsevs pose-study`: Monte Carlo of planar pose estimators against the Cramér–Rao
// bound, on synthetic projections (default) or on rendered images (--rendered).
#include <cstdio>
#include <sstream>
#include <string>
#include <vector>

#include "core/error.h"
#include "io/camera_io.h"
#include "io/file.h"
#include "io/yaml_util.h"
#include "studies/rendered_pose_study.h"
#include "tools/commands.h"

namespace pulsevs::tools {
namespace {

std::vector<double> ParseNumbers(const std::string& what, const std::string& s) {
  std::vector<double> out;
  std::stringstream ss(s);
  std::string item;
  while (std::getline(ss, item, ',')) {
    try {
      std::size_t used = 0;
      const double v = std::stod(item, &used);
      if (used != item.size()) throw std::invalid_argument(item);
      out.push_back(v);
    } catch (const std::exception&) {
      throw InputError(what + " '" + s + "': '" + item + "' is not a number");
    }
  }
  return out;
}

vision::PoseStudyCase ParsePose(const std::string& s) {
  if (s.find(',') == std::string::npos) return vision::NamedStudyPose(s);
  const std::vector<double> v = ParseNumbers("--pose", s);
  if (v.size() != 6) {
    throw InputError("--pose '" + s + "': expected tx,ty,tz,rx,ry,rz (m, θu rad), got " +
                     std::to_string(v.size()) + " numbers");
  }
  const std::string p = Pose::TranslationThetaUProblem({v[0], v[1], v[2]}, {v[3], v[4], v[5]});
  if (!p.empty()) throw InputError("--pose '" + s + "': " + p);
  return {s, Pose::FromTranslationThetaU({v[0], v[1], v[2]}, {v[3], v[4], v[5]})};
}

struct Args {
  std::string target = "paper-dots";
  std::string camera;
  std::vector<std::string> poses;
  std::string sigmas = "0.1,0.5,1.0";
  int trials = 1000;
  std::uint64_t seed = 1;
  std::string estimator = "ours";
  std::string format = "markdown";
  bool rendered = false;
  std::string output;
};

void CheckFormat(const std::string& format) {
  if (format != "markdown" && format != "csv") {
    throw InputError("--format '" + format + "': expected markdown or csv");
  }
}

// The study's options from the command line (no poses given: tilted and fronto).
vision::PoseStudyOptions StudyOptions(Args* args) {
  vision::PoseStudyOptions o;
  o.target = studies::LoadStudyTarget(args->target);
  if (!args->camera.empty()) o.camera = io::LoadCamera(args->camera);
  if (args->poses.empty()) args->poses = {"tilted", "fronto"};
  for (const auto& p : args->poses) o.poses.push_back(ParsePose(p));
  o.sigmas_px = ParseNumbers("--sigma", args->sigmas);
  o.trials = args->trials;
  o.seed = args->seed;
  o.estimator = args->estimator;
  return o;
}

std::string StudyTable(const vision::PoseStudyOptions& o, const Args& args) {
  if (args.rendered) return studies::RunRenderedPoseStudy(o, args.target, args.format);
  const auto rows = vision::RunPoseStudy(o);
  return args.format == "csv" ? vision::PoseStudyCsv(rows) : vision::PoseStudyMarkdown(rows);
}

void WriteTable(const std::string& text, const std::string& output) {
  if (output.empty()) {
    std::fputs(text.c_str(), stdout);
  } else {
    io::WriteFileAtomic(output, text);
  }
}

void RunPoseStudyCommand(Args* args) {
  CheckFormat(args->format);
  const vision::PoseStudyOptions o = StudyOptions(args);
  WriteTable(StudyTable(o, *args), args->output);
}

}  // namespace

void RegisterPoseStudyCommand(CLI::App& app) {
  auto args = std::make_shared<Args>();
  CLI::App* c = Subcommand(app, "pose-study");
  c->add_option("--target", args->target,
                "Target name under assets/targets (or 'paper-square', built in)")
      ->capture_default_str();
  c->add_option("--camera", args->camera, "Camera YAML; default: the built-in 640x480");
  c->add_option("--pose", args->poses,
                "X_CT as tx,ty,tz,rx,ry,rz (m, θu rad) or a name: tilted, fronto, desired; "
                "repeatable (default: tilted and fronto)");
  c->add_option("--sigma", args->sigmas, "Pixel noise sigmas, comma separated")
      ->capture_default_str();
  c->add_option("--trials", args->trials, "Trials per (pose, sigma)")->capture_default_str();
  c->add_option("--seed", args->seed, "Seed of the noise")->capture_default_str();
  c->add_option("--estimator", args->estimator,
                "ours | opencv-iterative | opencv-sqpnp | opencv-ippe")
      ->capture_default_str();
  c->add_option("--format", args->format, "markdown | csv")->capture_default_str();
  c->add_flag("--rendered", args->rendered,
              "Render images (sigma = gray-level noise), detect, estimate; adds the "
              "noise-free bias");
  c->add_option("--output", args->output, "Write the table here instead of stdout");
  c->callback([args]() { RunPoseStudyCommand(args.get()); });
}

}  // namespace pulsevs::tools
