// The parts on their own (bindings.h): poses as 4x4 arrays or (t, θu), cameras and targets
// as the CLI loads them, the renderer, the vision pipeline's estimate, the decoupled PBVS
// law, gain tuning and the gain schedules. Every conversion and check of a Python value is
// made with the GIL held; the C++ work that touches files, EGL or the vision pipeline runs
// with it released. Bad input raises pulsevs.InputError (a ValueError) with the library's
// one-line message, as the CLI prints it. Like tools/, python/ reaches control/, renderer/
// and vision/ only through sim/'s headers (scripts/check-structure.py): run_scenario.h brings
// the experiment (gain tuning, schedules, PBVS) and the vision loop (renderer, pipeline).
#include <pybind11/eigen.h>
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <Eigen/Core>
#include <cmath>
#include <cstdint>
#include <memory>
#include <mutex>
#include <optional>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include "core/camera.h"
#include "core/enum_names.h"
#include "core/error.h"
#include "core/image.h"
#include "core/pose.h"
#include "core/target.h"
#include "io/camera_io.h"
#include "io/png_io.h"
#include "io/target_io.h"
#include "python/bindings.h"
#include "sim/run_output.h"
#include "sim/run_scenario.h"
#include "sim/still_image.h"

namespace py = pybind11;

namespace pulsevs::python {
namespace {

using Array = py::array_t<double, py::array::c_style | py::array::forcecast>;

// "(480, 640)", "(3,)": a shape as Python writes it.
std::string ShapeText(const std::vector<py::ssize_t>& shape) {
  std::ostringstream os;
  os << "(";
  for (std::size_t i = 0; i < shape.size(); ++i) os << (i ? ", " : "") << shape[i];
  os << (shape.size() == 1 ? ",)" : ")");
  return os.str();
}
std::string ShapeText(const py::array& a) {
  return ShapeText(std::vector<py::ssize_t>(a.shape(), a.shape() + a.ndim()));
}

std::string TypeName(py::handle h) { return py::str(py::type::handle_of(h).attr("__name__")); }

// A float64 array of this exact shape from any array-like, else InputError naming `what`.
Array AsArray(py::handle h, const std::vector<py::ssize_t>& shape, const std::string& what) {
  const std::string want = ShapeText(shape);
  Array a = Array::ensure(h);
  if (!a)
    throw InputError(what + ": expected a float array of shape " + want + ", got " + TypeName(h));
  bool ok = a.ndim() == static_cast<py::ssize_t>(shape.size());
  for (std::size_t i = 0; ok && i < shape.size(); ++i) ok = a.shape(i) == shape[i];
  if (!ok) {
    throw InputError(what + ": expected an array of shape " + want + ", got shape " + ShapeText(a));
  }
  return a;
}

Eigen::Vector3d Vector3(py::handle h, const std::string& what) {
  const Array a = AsArray(h, {3}, what);
  return {a.at(0), a.at(1), a.at(2)};
}

// A copy of an Eigen matrix as a float64 array, by pybind11/eigen.h: (n,) for a column vector
// type, else (rows, cols).
template <class Derived>
py::array_t<double> ToArray(const Eigen::MatrixBase<Derived>& m) {
  return py::cast(m.eval());
}

py::array_t<double> PoseArray(const Pose& X) {
  Eigen::Matrix4d m = Eigen::Matrix4d::Identity();
  m.topLeftCorner<3, 3>() = X.rotation();
  m.topRightCorner<3, 1>() = X.translation();
  return ToArray(m);
}

Pose PoseFromTThetaU(const Eigen::Vector3d& t, const Eigen::Vector3d& tu, const std::string& what) {
  if (const std::string p = Pose::TranslationThetaUProblem(t, tu); !p.empty()) {
    throw InputError(what + ": " + p);
  }
  return Pose::FromTranslationThetaU(t, tu);
}

// A pose from a 4x4 homogeneous array [[R, p], [0 0 0 1]] (R a rotation to 1e-9) or from a
// pair (t, θu) of 3-vectors (m, rad); InputError naming `what` otherwise.
Pose PoseFrom(py::handle h, const std::string& what) {
  if ((py::isinstance<py::tuple>(h) || py::isinstance<py::list>(h)) && py::len(h) == 2) {
    const py::sequence s = py::reinterpret_borrow<py::sequence>(h);
    return PoseFromTThetaU(Vector3(s[0], what + " t"), Vector3(s[1], what + " thetau"), what);
  }
  Array a = Array::ensure(h);
  if (!a || a.ndim() != 2 || a.shape(0) != 4 || a.shape(1) != 4) {
    throw InputError(what + ": expected a 4x4 array or a pair (t, thetau), got " +
                     (a ? "shape " + ShapeText(a) : TypeName(h)));
  }
  const auto r = a.unchecked<2>();
  Eigen::Matrix3d R;
  Eigen::Vector3d p;
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) R(i, j) = r(i, j);
    p(i) = r(i, 3);
  }
  if (r(3, 0) != 0.0 || r(3, 1) != 0.0 || r(3, 2) != 0.0 || r(3, 3) != 1.0) {
    std::ostringstream os;
    os << what << ": expected the last row (0, 0, 0, 1), got (" << r(3, 0) << ", " << r(3, 1)
       << ", " << r(3, 2) << ", " << r(3, 3) << ")";
    throw InputError(os.str());
  }
  try {
    return Pose(R, p);
  } catch (const InputError& e) {
    throw InputError(what + ": " + e.what());
  }
}

// The paper case (φ_XF, φ_YF, φ_Z) in degrees at depth D, checked with `pulsevs render
// --case`'s messages.
control::PaperCase PaperCaseOf(double phi_xf, double phi_yf, double phi_z, double depth) {
  const control::PaperCase c{phi_xf, phi_yf, phi_z};
  if (const std::string p = control::PaperCaseProblem(c); !p.empty()) {
    throw InputError("--case: " + p);
  }
  if (!(depth > 0.0)) throw InputError("--depth: expected a positive distance in m");
  return c;
}

template <class E>
E ParseOrThrow(const std::string& s, const std::string& what) {
  const std::optional<E> e = ParseEnum<E>(s);
  if (!e) throw InputError(what + ": expected " + EnumChoices<E>() + ", got '" + s + "'");
  return *e;
}

// --- cameras and targets ---

struct Camera {
  PinholeCamera camera;
  std::string path;  // the file it was loaded from; "" when made from intrinsics
};

Camera LoadCamera(const std::string& name_or_path) {
  py::gil_scoped_release release;
  const std::string path = sim::ResolveCameraPath(name_or_path);
  return Camera{io::LoadCamera(path), path};
}

Camera PinholeFrom(int width, int height, double fx, double fy, double cx, double cy) {
  Camera c;
  c.camera.width = width;
  c.camera.height = height;
  c.camera.fx = fx;
  c.camera.fy = fy;
  c.camera.cx = cx;
  c.camera.cy = cy;
  c.camera.distortion_model = "none";
  if (const std::string p = c.camera.Validate(); !p.empty()) throw InputError("camera: " + p);
  return c;
}

struct Target {
  std::shared_ptr<const io::TargetAsset> asset;
  const PlanarTarget& target() const { return asset->target; }
};

Target LoadTarget(const std::string& name_or_dir) {
  py::gil_scoped_release release;
  return Target{std::make_shared<const io::TargetAsset>(io::LoadTarget(name_or_dir))};
}

Eigen::MatrixXd PointsOf(const std::vector<TargetFeature>& fs) {
  Eigen::MatrixXd m(static_cast<Eigen::Index>(fs.size()), 3);
  for (std::size_t i = 0; i < fs.size(); ++i) m.row(static_cast<Eigen::Index>(i)) = fs[i].p_TF_T;
  return m;
}

// --- images ---

// An 8-bit gray (H, W) or RGB (H, W, 3) array as an Image8 (copied, GIL held).
Image8 ImageFrom(py::handle h, const std::string& what) {
  if (!py::isinstance<py::array>(h)) {
    throw InputError(what + ": expected a uint8 array (H, W) or (H, W, 3), got " + TypeName(h));
  }
  const py::array in = py::reinterpret_borrow<py::array>(h);
  if (!in.dtype().is(py::dtype::of<std::uint8_t>())) {
    throw InputError(what + ": expected dtype uint8, got " + std::string(py::str(in.dtype())));
  }
  const bool rgb = in.ndim() == 3 && in.shape(2) == 3;
  if (in.ndim() != 2 && !rgb) {
    throw InputError(what + ": expected a uint8 array (H, W) or (H, W, 3), got shape " +
                     ShapeText(in));
  }
  const auto a = py::array_t<std::uint8_t, py::array::c_style>::ensure(in);
  Image8 img;
  img.Resize(static_cast<int>(a.shape(1)), static_cast<int>(a.shape(0)), rgb ? 3 : 1);
  std::copy(a.data(), a.data() + img.data.size(), img.data.begin());
  return img;
}

// --- the renderer ---

class PyRenderer {
 public:
  PyRenderer(const Camera& camera, const Target& target, sim::RenderRequest request)
      : camera_(camera), target_(target), request_(std::move(request)) {
    const renderer::RendererOptions o = sim::ValidRendererOptions(request_);
    py::gil_scoped_release release;
    renderer_ = std::make_unique<renderer::Renderer>(o);
    sim::LoadAsset(*target_.asset, renderer_.get(), request_.lod_bias, request_.print);
    renderer_->ReleaseFromThread();  // any thread may render next (one at a time: mu_)
  }

  py::array Render(py::handle X_CT_in, py::handle twist_in) {
    const Pose X_CT = PoseFrom(X_CT_in, "X_CT");
    Vector6d twist = Vector6d::Zero();
    if (!twist_in.is_none()) {
      const Array a = AsArray(twist_in, {6}, "twist");
      for (int i = 0; i < 6; ++i) twist[i] = a.at(i);
      if (!twist.allFinite()) throw InputError("twist: expected six finite numbers");
    }
    Image8 img;
    {
      py::gil_scoped_release release;
      const std::lock_guard<std::mutex> lock(mu_);
      sim::RenderRequest r = request_;
      r.twist = twist;
      sim::RenderFrame(r, X_CT, camera_.camera, renderer_.get(), &img);
      renderer_->ReleaseFromThread();
    }
    return ImageArray(std::move(img));
  }

  const renderer::GlInfo& info() const { return renderer_->info(); }
  const Camera& camera() const { return camera_; }
  const Target& target() const { return target_; }

 private:
  Camera camera_;
  Target target_;
  sim::RenderRequest request_;
  std::unique_ptr<renderer::Renderer> renderer_;
  std::mutex mu_;
};

std::unique_ptr<PyRenderer> MakeRenderer(
    const Camera& camera, const Target& target, const std::string& platform, double near_m,
    double far_m, int background, std::optional<double> lod_bias, std::optional<std::string> print,
    double noise, double blur, double brightness, double contrast, double exposure_time,
    const std::string& shutter, double readout, double irradiance, int msaa, std::uint64_t seed) {
  sim::RenderRequest r;
  r.target = target.asset->yaml_path;
  r.camera = camera.path;
  renderer::RendererOptions& o = r.renderer;
  o.platform = ParseOrThrow<renderer::EglPlatform>(platform, "platform");
  o.near_m = near_m;
  o.far_m = far_m;
  o.background_gray = background;
  o.formation.noise_sigma = noise;
  o.formation.blur_sigma_px = blur;
  o.formation.brightness = brightness;
  o.formation.contrast = contrast;
  o.formation.exposure_time_s = exposure_time;
  o.formation.shutter = ParseOrThrow<renderer::Shutter>(shutter, "shutter");
  o.formation.readout_s = readout;
  o.formation.irradiance_w_m2 = irradiance;
  o.formation.msaa_samples = msaa;
  o.formation.seed = seed;
  r.lod_bias = lod_bias;
  if (print) r.print = ParseOrThrow<io::TargetPrint>(*print, "print");
  return std::make_unique<PyRenderer>(camera, target, std::move(r));
}

// --- the estimator ---

struct Estimate {
  std::string status, message;
  std::optional<Pose> X_CT;
  vision::Matrix6d covariance = vision::Matrix6d::Zero();
  double rms_reprojection_px = 0.0, chi2 = 0.0;
  int num_points = 0;
  bool ok = false;
};

class Estimator {
 public:
  explicit Estimator(const Target& target) : target_(target) {
    py::gil_scoped_release release;
    pipeline_ = std::make_unique<vision::VisionPipeline>(target_.target());
  }

  Estimate Run(py::handle image_in, const Camera& camera, py::handle prior_in) {
    const Image8 img = ImageFrom(image_in, "image");
    const PinholeCamera& cam = camera.camera;
    if (img.width != cam.width || img.height != cam.height) {
      throw InputError("image: expected " + std::to_string(cam.height) + " x " +
                       std::to_string(cam.width) + " pixels (the camera's height x width), got " +
                       std::to_string(img.height) + " x " + std::to_string(img.width));
    }
    std::optional<Pose> prior;
    if (!prior_in.is_none()) prior = PoseFrom(prior_in, "prior");
    vision::VisionResult vr;
    {
      py::gil_scoped_release release;
      const std::lock_guard<std::mutex> lock(mu_);
      vr = pipeline_->Estimate(img, cam, prior ? &*prior : nullptr);
    }
    Estimate e;
    e.status = NameOf(vr.status);
    e.message = vr.message;
    e.ok = vr.ok();
    if (vr.status == vision::Status::kOk || vr.status == vision::Status::kAmbiguous) {
      e.X_CT = vr.X_CT;
      e.covariance = vr.covariance;
    }
    e.rms_reprojection_px = vr.rms_reprojection_px;
    e.chi2 = vr.pose.chi2;
    e.num_points = static_cast<int>(vr.correspondences.size());
    return e;
  }

 private:
  Target target_;
  std::unique_ptr<vision::VisionPipeline> pipeline_;
  std::mutex mu_;
};

// --- control ---

struct PbvsLaw {
  double lambda_v = 1.0, lambda_w = 1.0;
};

double Gain(double g, const std::string& what) {
  if (!(std::isfinite(g) && g >= 0.0)) {
    throw InputError(what + ": expected a finite gain >= 0 (1/s), got " + std::to_string(g));
  }
  return g;
}

py::object GainAt(const control::ChannelSchedule& s, py::handle t_in) {
  const double T = s.period();
  auto at = [&](double t) {
    if (!std::isfinite(t)) throw InputError("t: expected finite times (s)");
    double u = t - std::floor(t / T) * T;  // the period's phase, in [0, T]
    if (u >= T) u = 0.0;
    return s.GainAt(u);
  };
  if (py::isinstance<py::float_>(t_in) || py::isinstance<py::int_>(t_in)) {
    return py::float_(at(py::cast<double>(t_in)));
  }
  Array t = Array::ensure(t_in);
  if (!t) throw InputError("t: expected a time or an array of times (s), got " + TypeName(t_in));
  py::array_t<double> g(std::vector<py::ssize_t>(t.shape(), t.shape() + t.ndim()));
  const double* in = t.data();
  double* out = g.mutable_data();
  for (py::ssize_t i = 0; i < t.size(); ++i) out[i] = at(in[i]);
  return g;
}

void BindPoses(py::module_& m) {
  // --- poses ---
  m.def(
      "pose",
      [](py::handle t, py::handle thetau) {
        return PoseArray(PoseFromTThetaU(Vector3(t, "t"), Vector3(thetau, "thetau"), "pose"));
      },
      py::arg("t"), py::arg("thetau"),
      "X_AB as a 4x4 array from the translation t = p_AoBo_A (m) and the rotation vector "
      "thetau = angle * axis of R_AB (rad, Rodrigues; core/pose.h).");
  m.def(
      "t_thetau",
      [](py::handle X) {
        const Pose p = PoseFrom(X, "X");
        return py::make_tuple(ToArray(p.translation()), ToArray(p.ThetaU()));
      },
      py::arg("X"),
      "(t, thetau) of a pose X_AB (4x4 array, or a (t, thetau) pair): t in m, thetau the "
      "rotation vector, angle in [0, pi] (rad; at pi the axis's largest component is positive).");
  m.def(
      "paper_initial_pose",
      [](double phi_xf, double phi_yf, double phi_z, double depth) {
        return PoseArray(
            control::PaperInitialPose(PaperCaseOf(phi_xf, phi_yf, phi_z, depth), depth));
      },
      py::arg("phi_xf_deg"), py::arg("phi_yf_deg"), py::arg("phi_z_deg"), py::arg("depth_m") = 0.5,
      "X_C*C0, the paper's initial camera pose in the desired camera frame (method.md 7): "
      "Rot((phi_xf, phi_yf, 0)) Rot_z(phi_z), turning about the target centre at depth D (deg, "
      "m).");
  m.def(
      "paper_case_X_CT",
      [](double phi_xf, double phi_yf, double phi_z, double depth) {
        PaperCaseOf(phi_xf, phi_yf, phi_z, depth);
        return PoseArray(sim::PaperCaseX_CT(phi_xf, phi_yf, phi_z, depth));
      },
      py::arg("phi_xf_deg"), py::arg("phi_yf_deg"), py::arg("phi_z_deg"), py::arg("depth_m") = 0.5,
      "X_CT, the target in the camera at the paper's initial pose (X_C*C0^-1 X_C*T with "
      "X_C*T = (I, (0, 0, D))): what `pulsevs render --case` renders.");
}

void BindCamera(py::module_& m) {
  // --- cameras and targets ---
  py::class_<Camera>(
      m, "Camera",
      "Pinhole intrinsics in OpenCV's pixel convention (u = fx x + cx, v = fy y + "
      "cy; x = X/Z, y = Y/Z in C, +z forward, +y down), as a camera file gives them.")
      .def(py::init(&LoadCamera), py::arg("name_or_path") = "default-640x480",
           "Loads assets/cameras/<name>.yaml, or a camera YAML path (camera_info layout), as a "
           "scenario's vision.camera resolves it.")
      .def_static("pinhole", &PinholeFrom, py::arg("width"), py::arg("height"), py::arg("fx"),
                  py::arg("fy"), py::arg("cx"), py::arg("cy"),
                  "A camera without lens distortion from its intrinsics (px), validated as a file.")
      .def_property_readonly("path", [](const Camera& c) { return c.path; })
      .def_property_readonly("width", [](const Camera& c) { return c.camera.width; })
      .def_property_readonly("height", [](const Camera& c) { return c.camera.height; })
      .def_property_readonly("fx", [](const Camera& c) { return c.camera.fx; })
      .def_property_readonly("fy", [](const Camera& c) { return c.camera.fy; })
      .def_property_readonly("cx", [](const Camera& c) { return c.camera.cx; })
      .def_property_readonly("cy", [](const Camera& c) { return c.camera.cy; })
      .def_property_readonly(
          "K", [](const Camera& c) { return ToArray(IntrinsicMatrix(c.camera)); },
          "[[fx, 0, cx], [0, fy, cy], [0, 0, 1]] (px)")
      .def_property_readonly("distortion_model",
                             [](const Camera& c) { return c.camera.distortion_model; })
      .def_property_readonly(
          "distortion",
          [](const Camera& c) {
            return ToArray(Eigen::VectorXd(Eigen::Map<const Eigen::VectorXd>(
                c.camera.distortion.data(),
                static_cast<Eigen::Index>(c.camera.distortion.size()))));
          },
          "the lens coefficients in the model's order (empty: none)")
      .def_property_readonly("has_distortion",
                             [](const Camera& c) { return c.camera.HasDistortion(); })
      .def_property_readonly(
          "has_sensor", [](const Camera& c) { return c.camera.sensor.has_value(); },
          "whether the file has a sensor: section (EMVA 1288 model)")
      .def("__repr__", [](const Camera& c) {
        std::ostringstream os;
        os << "Camera(" << c.camera.width << "x" << c.camera.height << ", fx=" << c.camera.fx
           << ", fy=" << c.camera.fy << ", cx=" << c.camera.cx << ", cy=" << c.camera.cy
           << (c.path.empty() ? "" : ", path='" + c.path + "'") << ")";
        return os.str();
      });
}

void BindTarget(py::module_& m) {
  py::class_<Target>(
      m, "Target",
      "A planar target asset: features in the plane z = 0 of its frame T (m), "
      "printed face seen from -z; X_CT = (I, (0, 0, D)) is the fronto-parallel view.")
      .def(py::init(&LoadTarget), py::arg("name_or_dir") = "paper-dots",
           "Loads assets/targets/<name>/target.yaml, a folder holding target.yaml or a target "
           "YAML path, as `pulsevs render --target` does.")
      .def_property_readonly("name", [](const Target& t) { return t.target().name; })
      .def_property_readonly("path", [](const Target& t) { return t.asset->yaml_path; })
      .def_property_readonly(
          "points", [](const Target& t) { return ToArray(PointsOf(t.target().features)); },
          "the pose features p_TF_T, (N, 3), m, in estimation order")
      .def_property_readonly(
          "radii",
          [](const Target& t) {
            Eigen::VectorXd r(static_cast<Eigen::Index>(t.target().features.size()));
            for (Eigen::Index i = 0; i < r.size(); ++i) r(i) = t.target().features[i].radius_m;
            return ToArray(r);
          },
          "the features' disc radii (m; 0 for corners)")
      .def_property_readonly(
          "kinds",
          [](const Target& t) {
            std::vector<std::string> k;
            for (const TargetFeature& f : t.target().features) {
              k.push_back(f.kind == FeatureKind::kDisc ? "disc" : "corner");
            }
            return k;
          },
          "'disc' or 'corner' per feature")
      .def_property_readonly(
          "markers", [](const Target& t) { return ToArray(PointsOf(t.target().markers)); },
          "the disambiguation marks in T, (K, 3), m")
      .def_property_readonly(
          "plate_size",
          [](const Target& t) {
            return py::make_tuple(t.target().plate_width_m, t.target().plate_height_m);
          },
          "(width along x, height along y), m")
      .def_property_readonly(
          "print", [](const Target& t) { return std::string(NameOf(t.asset->print)); },
          "how the renderer draws the print by default: 'texture' or 'discs'")
      .def_property_readonly("lod_bias", [](const Target& t) { return t.asset->lod_bias; })
      .def_property_readonly(
          "symmetries",
          [](const Target& t) {
            std::vector<int> a;
            for (const TargetSymmetry& s : t.target().symmetries) a.push_back(s.angle_deg);
            return a;
          },
          "the plate's quarter-turn symmetries about +z of T (deg), identity excluded")
      .def("__repr__", [](const Target& t) {
        return "Target('" + t.target().name + "', " + std::to_string(t.target().features.size()) +
               " features)";
      });
}

void BindImagesAndRenderer(py::module_& m) {
  // --- images ---
  // (read_png: bind_run.cc)
  m.def(
      "write_png",
      [](const std::string& path, py::handle image) {
        const Image8 img = ImageFrom(image, "image");
        py::gil_scoped_release release;
        io::WritePng(path, img);
      },
      py::arg("path"), py::arg("image"),
      "Writes a uint8 (H, W) gray or (H, W, 3) RGB array as PNG, atomically.");

  // --- the renderer ---
  py::class_<PyRenderer>(
      m, "Renderer",
      "The headless EGL renderer of one target seen by one camera: one GL "
      "context, made here and reused by every render (from any thread, one render at a time).")
      .def(py::init(&MakeRenderer), py::arg("camera"), py::arg("target"), py::kw_only(),
           py::arg("platform") = "auto", py::arg("near") = 0.01, py::arg("far") = 100.0,
           py::arg("background") = 0, py::arg("lod_bias") = py::none(),
           py::arg("print") = py::none(), py::arg("noise") = 0.0, py::arg("blur") = 0.0,
           py::arg("brightness") = 1.0, py::arg("contrast") = 1.0, py::arg("exposure_time") = 0.0,
           py::arg("shutter") = "global", py::arg("readout") = 0.0,
           py::arg("irradiance") = renderer::ImageFormation::kDefaultIrradiance,
           py::arg("msaa") = 0, py::arg("seed") = 1,
           "The options of `pulsevs render` (--platform, --near, --far (m), --background (gray), "
           "--lod-bias, --print, --noise (gray levels), --blur (px), --brightness, --contrast, "
           "--exposure-time (s), --shutter, --readout (s), --irradiance (W/m2), --msaa, --seed). "
           "Raises RendererError when no EGL context can be had.")
      .def("render", &PyRenderer::Render, py::arg("X_CT"), py::arg("twist") = py::none(),
           "The 8-bit gray image (H, W) uint8 of the target at X_CT (pose of T in the camera C: "
           "4x4 array or (t, thetau)), as `pulsevs render --pose` draws it. twist: the camera's "
           "body twist (vx, vy, vz, wx, wy, wz) in C (m/s, rad/s) over the exposure, which ends "
           "at X_CT.")
      .def_property_readonly("camera", &PyRenderer::camera)
      .def_property_readonly("target", &PyRenderer::target)
      .def_property_readonly("platform", [](const PyRenderer& r) { return r.info().platform; })
      .def_property_readonly("gl_renderer",
                             [](const PyRenderer& r) { return r.info().gl_renderer; });
}

void BindEstimator(py::module_& m) {
  // --- the estimator ---
  py::class_<Estimate>(m, "Estimate",
                       "The vision pipeline's result: status ('ok', 'ambiguous', "
                       "'too_few_features', 'lost', 'failed'); unpacks as (X_CT, covariance).")
      .def_readonly("status", &Estimate::status)
      .def_readonly("message", &Estimate::message)
      .def_readonly("ok", &Estimate::ok)
      .def_property_readonly(
          "X_CT",
          [](const Estimate& e) -> py::object {
            if (!e.X_CT) return py::none();
            return PoseArray(*e.X_CT);
          },
          "the estimated pose of T in C, 4x4 (None unless status is 'ok' or 'ambiguous')")
      .def_property_readonly(
          "covariance", [](const Estimate& e) { return ToArray(e.covariance); },
          "6x6 covariance of (dp, dtheta): p_CoTo_C = p + dp (m), R_CT = exp([dtheta]x) R (rad, "
          "in C); zeros when there is no pose")
      .def_readonly("rms_reprojection_px", &Estimate::rms_reprojection_px)
      .def_readonly("chi2", &Estimate::chi2)
      .def_readonly("num_points", &Estimate::num_points, "correspondences used")
      .def("__iter__",
           [](const Estimate& e) {
             py::object X = e.X_CT ? py::object(PoseArray(*e.X_CT)) : py::object(py::none());
             return py::iter(py::make_tuple(X, ToArray(e.covariance)));
           })
      .def("__repr__", [](const Estimate& e) {
        return "Estimate(status='" + e.status + "', num_points=" + std::to_string(e.num_points) +
               ")";
      });
  py::class_<Estimator>(
      m, "Estimator",
      "The vision pipeline of one target (detection, IPPE + Ceres, the "
      "disc-centre bias correction, Gauss-Newton covariance), reused over images.")
      .def(py::init<const Target&>(), py::arg("target"))
      .def("estimate", &Estimator::Run, py::arg("image"), py::arg("camera"),
           py::arg("prior") = py::none(),
           "Estimate of X_CT from a uint8 image (H, W) or (H, W, 3) of the camera's size; "
           "prior (X_CT) resolves the planar ambiguity. A failure is a status, not an error.");
  m.def(
      "estimate",
      [](py::handle image, const Camera& camera, const Target& target, py::handle prior) {
        Estimator e(target);
        return e.Run(image, camera, prior);
      },
      py::arg("image"), py::arg("camera"), py::arg("target"), py::arg("prior") = py::none(),
      "Estimator(target).estimate(image, camera, prior): the pose X_CT and its covariance "
      "(`pose, cov = estimate(...)`), with the pipeline's default options as `pulsevs render "
      "--estimate` uses them.");
}

void BindPbvs(py::module_& m) {
  // --- control ---
  m.def(
      "error_norms",
      [](py::handle X) {
        const control::ErrorNorms e = control::ErrorNormsOf(PoseFrom(X, "X_CsC"));
        return py::make_tuple(e.translation_m, e.rotation_rad);
      },
      py::arg("X_CsC"),
      "(|t| in m, |thetau| in rad) of the error X_C*C: what gain tuning equalises.");
  py::class_<PbvsLaw>(m, "DecoupledPbvs",
                      "Fully decoupled PBVS (paper eq. 11-12): from the error X_C*C = (R, t), the "
                      "camera twist in C, v = -lambda_v R^T t, w = -lambda_w thetau.")
      .def(py::init([](double lv, double lw) {
             return PbvsLaw{Gain(lv, "lambda_v"), Gain(lw, "lambda_w")};
           }),
           py::arg("lambda_v") = 1.0, py::arg("lambda_w") = 1.0, "channel gains, 1/s")
      .def_readonly("lambda_v", &PbvsLaw::lambda_v)
      .def_readonly("lambda_w", &PbvsLaw::lambda_w)
      .def(
          "twist",
          [](const PbvsLaw& l, py::handle X) {
            const control::UnitCommand c = control::DecoupledPbvs(PoseFrom(X, "X_CsC"));
            Eigen::VectorXd v(6);
            v << l.lambda_v * c.v_hat, l.lambda_w * c.w_hat;
            return ToArray(v);
          },
          py::arg("X_CsC"), "(vx, vy, vz, wx, wy, wz): the camera's body twist in C (m/s, rad/s)")
      .def_static(
          "unit_command",
          [](py::handle X) {
            const control::UnitCommand c = control::DecoupledPbvs(PoseFrom(X, "X_CsC"));
            return py::make_tuple(ToArray(c.v_hat), ToArray(c.w_hat));
          },
          py::arg("X_CsC"),
          "(v_hat, w_hat) = (-R^T t, -thetau): the command per unit gain, before the (pulsed) "
          "channel gains")
      .def("__repr__", [](const PbvsLaw& l) {
        std::ostringstream os;
        os << "DecoupledPbvs(lambda_v=" << l.lambda_v << ", lambda_w=" << l.lambda_w << ")";
        return os.str();
      });
}

void BindTuning(py::module_& m) {
  py::class_<control::GainTuning>(m, "GainTuning",
                                  "Equal convergence time (paper eq. 13-17): the weights, their "
                                  "quantised duty cycles d = n/M and the gains lambda d.")
      .def_readonly("e_v0_m", &control::GainTuning::e_v0)
      .def_readonly("e_w0_rad", &control::GainTuning::e_w0)
      .def_readonly("n_real", &control::GainTuning::n_real, "eq. 15 before rounding up")
      .def_readonly("n_ticks", &control::GainTuning::n_ticks, "N, control ticks")
      .def_readonly("weight_v", &control::GainTuning::weight_v, "eq. 16, before quantisation")
      .def_readonly("weight_w", &control::GainTuning::weight_w)
      .def_readonly("pulses_v", &control::GainTuning::pulses_v, "n = d M")
      .def_readonly("pulses_w", &control::GainTuning::pulses_w)
      .def_readonly("duty_v", &control::GainTuning::duty_v)
      .def_readonly("duty_w", &control::GainTuning::duty_w)
      .def_readonly("lambda_", &control::GainTuning::lambda)
      .def_property_readonly("lambda_v", &control::GainTuning::lambda_v, "lambda d_v, 1/s")
      .def_property_readonly("lambda_w", &control::GainTuning::lambda_w, "lambda d_w, 1/s")
      .def_property_readonly("ratio", &control::GainTuning::ratio, "lambda_v / lambda_w")
      .def(
          "to_dict",
          [](const control::GainTuning& g) {
            return py::module_::import("json").attr("loads")(sim::TuningJson(g).dump());
          },
          "as summary.json's \"tuning\" block")
      .def("__repr__", [](const control::GainTuning& g) {
        std::ostringstream os;
        os << "GainTuning(n_ticks=" << g.n_ticks << ", duty_v=" << g.duty_v
           << ", duty_w=" << g.duty_w << ")";
        return os.str();
      });
  m.def(
      "tune_gains",
      [](double e_v0, double e_w0, double lambda, double e_final, double ts, int resolution,
         const std::string& quantization) {
        const control::GainTuningOptions o{
            lambda, e_final, ts, resolution,
            ParseOrThrow<control::Quantization>(quantization, "quantization")};
        return control::TuneGains(e_v0, e_w0, o);
      },
      py::arg("e_v0_m"), py::arg("e_w0_rad"), py::kw_only(), py::arg("lambda_") = 1.0,
      py::arg("e_final") = 1e-3, py::arg("ts") = 0.002, py::arg("resolution") = 20,
      py::arg("quantization") = "nearest",
      "Gain tuning from the initial error norms (m, rad; error_norms(X_C*C0)): lambda_ (1/s), "
      "e_final (m and rad), ts (s), resolution M = tbar/ts, quantization nearest/floor/ceil.");
}

void BindSchedule(py::module_& m) {
  py::class_<control::ChannelSchedule>(
      m, "Schedule",
      "One channel's gain over a vision period tbar = M ts (paper III.B): gain (constant "
      "lambda d), pwm (one pulse n ts wide at the start), pfm (n pulses ts wide at k tbar/n), "
      "pfm-grid (pulse k in tick slot floor(k M/n)); duty 1 is always on.")
      .def(py::init([](const std::string& mode, int pulses, double amplitude, int ticks_per_period,
                       double ts) {
             return control::ChannelSchedule(ParseOrThrow<control::Modulation>(mode, "mode"),
                                             amplitude, pulses, ticks_per_period, ts);
           }),
           py::arg("mode"), py::arg("pulses"), py::kw_only(), py::arg("amplitude") = 1.0,
           py::arg("ticks_per_period") = 20, py::arg("ts") = 0.002,
           "mode gain/pwm/pfm/pfm-grid, pulses n in [1, M] (duty n/M), amplitude lambda (1/s), "
           "ticks_per_period M, ts (s)")
      .def_property_readonly("mode",
                             [](const control::ChannelSchedule& s) { return NameOf(s.mode()); })
      .def_property_readonly("duty", &control::ChannelSchedule::duty)
      .def_property_readonly("pulses", &control::ChannelSchedule::pulses)
      .def_property_readonly("period", &control::ChannelSchedule::period, "tbar, s")
      .def_property_readonly("on_gain", &control::ChannelSchedule::on_gain,
                             "the gain while on (1/s): lambda, or lambda d for gain")
      .def_property_readonly(
          "on_intervals",
          [](const control::ChannelSchedule& s) {
            Eigen::MatrixXd a(static_cast<Eigen::Index>(s.on_intervals().size()), 2);
            for (std::size_t i = 0; i < s.on_intervals().size(); ++i) {
              a.row(static_cast<Eigen::Index>(i)) << s.on_intervals()[i].begin,
                  s.on_intervals()[i].end;
            }
            return ToArray(a);
          },
          "(K, 2) [begin, end) of each pulse within [0, tbar], s")
      .def("mean_gain", &control::ChannelSchedule::MeanGain, "exact mean over a period (lambda d)")
      .def("gain_at", &GainAt, py::arg("t"),
           "the gain (1/s) at time t (s; a number or an array), right-continuous, the period's "
           "schedule repeated every tbar from t = 0");
}

}  // namespace

void BindParts(py::module_& m) {
  py::register_exception<renderer::RendererError>(m, "RendererError", PyExc_RuntimeError).doc() =
      "No EGL display or GL context could be had (the message says which calls failed). A "
      "RuntimeError.";
  BindPoses(m);
  BindCamera(m);
  BindTarget(m);
  BindImagesAndRenderer(m);
  BindEstimator(m);
  BindPbvs(m);
  BindTuning(m);
  BindSchedule(m);
}

}  // namespace pulsevs::python
