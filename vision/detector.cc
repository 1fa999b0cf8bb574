#include "vision/detector.h"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <opencv2/calib3d.hpp>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>
#include <sstream>

#include "core/lens.h"

namespace pulsevs::vision {

namespace {

struct Rect {
  int x0, y0, x1, y1;  // [x0, x1) × [y0, y1)
};

// The seed samples of a scan: nx × ny pixels every `s` px, from (x0 + s/2, y0 + s/2).
struct SampleGrid {
  int x0, y0, s, nx, ny;
  int X(int i) const { return x0 + s / 2 + i * s; }
  int Y(int j) const { return y0 + s / 2 + j * s; }
};

int Otsu(const int* hist, int total) {
  double sum = 0.0;
  for (int i = 0; i < 256; ++i) sum += static_cast<double>(i) * hist[i];
  double sum_b = 0.0, best = -1.0;
  int w_b = 0, thr = 128;
  for (int t = 0; t < 256; ++t) {
    w_b += hist[t];
    if (w_b == 0) continue;
    const int w_f = total - w_b;
    if (w_f == 0) break;
    sum_b += static_cast<double>(t) * hist[t];
    const double m_b = sum_b / w_b, m_f = (sum - sum_b) / w_f;
    const double between = static_cast<double>(w_b) * w_f * (m_b - m_f) * (m_b - m_f);
    if (between > best) {
      best = between;
      thr = t;
    }
  }
  return thr;
}

// 3x3 homography mapping 4 plane points to 4 image points (exact), false if degenerate.
bool Homography4(const std::array<Eigen::Vector2d, 4>& a, const std::array<Eigen::Vector2d, 4>& b,
                 Eigen::Matrix3d* H) {
  Eigen::Matrix<double, 8, 8> A;
  Eigen::Matrix<double, 8, 1> r;
  for (int i = 0; i < 4; ++i) {
    const double x = a[i].x(), y = a[i].y(), u = b[i].x(), v = b[i].y();
    A.row(2 * i) << x, y, 1, 0, 0, 0, -u * x, -u * y;
    A.row(2 * i + 1) << 0, 0, 0, x, y, 1, -v * x, -v * y;
    r[2 * i] = u;
    r[2 * i + 1] = v;
  }
  Eigen::FullPivLU<Eigen::Matrix<double, 8, 8>> lu(A);
  if (!lu.isInvertible()) return false;
  const Eigen::Matrix<double, 8, 1> h = lu.solve(r);
  if (!h.allFinite()) return false;
  *H << h[0], h[1], h[2], h[3], h[4], h[5], h[6], h[7], 1.0;
  return true;
}

Eigen::Vector2d Apply(const Eigen::Matrix3d& H, const Eigen::Vector2d& p) {
  const Eigen::Vector3d q = H * Eigen::Vector3d(p.x(), p.y(), 1.0);
  return q.head<2>() / q.z();
}

// |det| of the homography's Jacobian at p (local area scale).
double AreaScale(const Eigen::Matrix3d& H, const Eigen::Vector2d& p) {
  return std::abs(HomographyJacobian(H, p).determinant());
}

// The affine map (as a homography with last row (0, 0, 1)) taking a[k] to b[k], k < 3;
// false if either triangle is degenerate.
bool Affine3(const std::array<Eigen::Vector2d, 3>& a, const std::array<Eigen::Vector2d, 3>& b,
             Eigen::Matrix3d* H) {
  Eigen::Matrix2d A, B;
  A << a[1] - a[0], a[2] - a[0];
  B << b[1] - b[0], b[2] - b[0];
  const double scale = A.cwiseAbs().maxCoeff() * B.cwiseAbs().maxCoeff();
  if (!(std::abs(A.determinant() * B.determinant()) > 1e-9 * scale * scale)) return false;
  const Eigen::Matrix2d L = B * A.inverse();
  H->setIdentity();
  H->topLeftCorner<2, 2>() = L;
  H->topRightCorner<2, 1>() = b[0] - L * a[0];
  return true;
}

double Cross(const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
  return a.x() * b.y() - a.y() * b.x();
}

double SignedArea(const std::array<Eigen::Vector2d, 4>& q) {
  double s = 0.0;
  for (int i = 0; i < 4; ++i) s += Cross(q[i], q[(i + 1) % 4]);
  return 0.5 * s;
}

// A three-corner hypothesis needs its best rival's shape mismatch above factor × its own +
// margin (a wrong corner at 45° tilt already costs about 0.5 over four blobs).
constexpr double kShapeRivalFactor = 3.0;
constexpr double kShapeRivalMargin = 0.2;

// Refine's binary blob: the flood-filled dark pixels, their centroid and second moments.
struct BinaryBlob {
  double n = 0.0;  // pixel count
  Eigen::Vector2d centre = Eigen::Vector2d::Zero();
  Eigen::Matrix2d S = Eigen::Matrix2d::Zero();
};

// Refine's gray-weighted window: inside iff dᵀ M d <= 1 (window Mw, rim Mr; Me the binary
// ellipse itself, for the centre's noise model).
struct GrayWindow {
  Eigen::Matrix2d Mw = Eigen::Matrix2d::Zero(), Mr = Eigen::Matrix2d::Zero();
  Eigen::Matrix2d Me = Eigen::Matrix2d::Zero();
  double hx = 0.0, hy = 0.0;  // half extent of the rim, px
};

// Plate level and noise on the rim, and the darkest window pixel. sigma: the gray noise
// before the 8-bit clip at 255 (CensoredSigma); noise: the rim's own standard deviation.
struct Rim {
  double paper = 0.0, noise = 0.0, sigma = 0.0;
  int ink = 255;
};

// Sums over the window, about the pixel nearest its centre: gray weights (s*) and the
// indicator of their linear range (l*).
struct WindowSums {
  double sw = 0, sx = 0, sy = 0, sxx = 0, syy = 0, sxy = 0;
  double ln = 0, lx = 0, lxx = 0, ly = 0, lyy = 0, lxy = 0;
};

// A disc or marker where the prior puts it: centre and radius, px.
struct PredictedDisc {
  Eigen::Vector2d uv;
  double r;
};

// One assignment of blobs to the target's features and markers, and what ranks it.
struct Hypothesis {
  std::vector<int> f, mk;  // blob per feature / marker, −1 if none
  int nfeat = 0, nmark = 0;
  double ss = 0.0;       // summed squared distances of the matches to their predictions, px²
  double shape = -1.0;   // three-corner hypotheses: summed EllipseShapeMismatch of the matches
  double x_dir_u = 0.0;  // image u-component of target +x at the centre
};

}  // namespace

Eigen::Vector2d ImagedDiscCentreOffset(const Pose& X_CT, const PinholeCamera& camera,
                                       const Eigen::Vector3d& centre_T, double radius_m) {
  if (camera.HasDistortion()) {  // the centroid of the distorted image (core/lens.h)
    const std::optional<Eigen::Vector2d> g =
        DistortedDiscCentroid(X_CT, camera, centre_T.head<2>(), radius_m);
    const Eigen::Vector2d u = DistortedPixel(camera, X_CT * centre_T);
    if (!g || !u.allFinite()) return Eigen::Vector2d::Zero();
    return *g - u;
  }
  const Eigen::Matrix3d H = PlaneToPixelHomography(X_CT, camera);
  const std::optional<Eigen::Vector2d> c = ImagedCircleCentre(H, centre_T.head<2>(), radius_m);
  const Eigen::Vector3d pc = H * Eigen::Vector3d(centre_T.x(), centre_T.y(), 1.0);
  if (!c || !(pc.z() > 0.0)) return Eigen::Vector2d::Zero();
  return *c - pc.head<2>() / pc.z();
}

std::string DetectorOptions::Validate() const {
  std::ostringstream os;
  if (seed_stride < 1 || seed_stride > 16) {
    os << "seed_stride must be in 1..16, got " << seed_stride;
  } else if (threshold < -1 || threshold > 255) {
    os << "threshold must be -1 (Otsu) or 0..255, got " << threshold;
  } else if (!(min_radius_px > 0.0) || !(max_radius_px > min_radius_px)) {
    os << "need 0 < min_radius_px < max_radius_px, got " << min_radius_px << ", " << max_radius_px;
  } else if (!(max_shape_error > 0.0) || !(size_tolerance > 0.0) || !(gate_fraction > 0.0) ||
             !(gate_fraction < 1.0)) {
    os << "max_shape_error and size_tolerance must be > 0 and gate_fraction in (0, 1)";
  } else if (!(track_margin_px >= 0.0) || !(sigma_floor_px > 0.0) || corner_window_px < 1) {
    os << "track_margin_px >= 0, sigma_floor_px > 0 and corner_window_px >= 1 required";
  } else if (!(smooth_above_sigma >= 0.0) || !(smooth_sigma_px > 0.0 && smooth_sigma_px <= 4.0)) {
    os << "smooth_above_sigma >= 0 and smooth_sigma_px in (0, 4] required, got "
       << smooth_above_sigma << ", " << smooth_sigma_px;
  }
  return os.str();
}

struct TargetDetector::Impl {
  PlanarTarget target;
  DetectorOptions options;
  std::string options_problem;        // options.Validate(), once
  bool corners = false;               // checkerboard
  std::array<int, 4> corner_index{};  // features at the outer corners (−,−)(+,−)(+,+)(−,+)
  double corner_orientation = 1.0;    // sign of the corner quad's area in T
  double min_spacing_T = 0.0;         // smallest distance between two features/markers
  std::vector<std::uint8_t> gray;     // RGB -> gray scratch
  std::vector<std::uint16_t> smooth_rows;  // Denoise scratch (horizontal pass)
  std::vector<std::uint8_t> smooth;        // the smoothed frame
  std::vector<int> smooth_acc;             // one row of the vertical pass
  std::vector<int> smooth_kernel;          // MakeSmoothKernel, at construction
  double smooth_noise_scale = 1.0;
  // The frame's own pixel noise over that of the image measured (1: not smoothed). Each
  // centre's σ uses the frame's noise: the weighted centroid is linear in the gray levels,
  // so smoothing does not reduce its error, only the noise seen in the smoothed pixels.
  double noise_scale = 1.0;
  struct Run {
    int i0, i1, j, parent;
  };
  struct Comp {
    int imin, imax, jmin, jmax, count;
  };
  std::vector<Run> runs;
  std::vector<int> row_start, comp_of;
  std::vector<Comp> comps;
  std::vector<Blob> blobs;
  // Scratch of Refine's flood fill.
  mutable std::vector<std::uint8_t> fill_mark;
  mutable std::vector<int> fill_stack;

  const std::uint8_t* Gray(const Image8& im);
  const std::uint8_t* Denoise(const std::uint8_t* g, int w, int h);
  void MakeSmoothKernel();
  void Scan(const std::uint8_t* g, int w, int h, const Rect& r, std::vector<Blob>* out);
  int SampleThreshold(const std::uint8_t* g, int w, const SampleGrid& grid) const;
  void FindDarkRuns(const std::uint8_t* g, int w, const SampleGrid& grid, int thr);
  int RunRoot(int a);
  void JoinRuns(int ny);
  void CollectComponents(int nx, int ny);
  bool Refine(const std::uint8_t* g, int w, int h, int thr, Rect box, Blob* b) const;
  bool FillDarkBlob(const std::uint8_t* g, int w, int h, int thr, const Rect& box,
                    BinaryBlob* bin) const;
  bool GrayPass(const std::uint8_t* g, int w, int h, int thr, const GrayWindow& win,
                Eigen::Vector2d* c, Blob* b, double* moved) const;
  Eigen::Matrix2d CentreCovariance(const std::uint8_t* g, int w, const GrayWindow& win,
                                   const Eigen::Vector2d& c, int y_lo, int y_hi, const Rim& rim,
                                   const WindowSums& s, double mx, double my) const;
  bool PlausibleShape(const BinaryBlob& bin, const Blob& b) const;
  void TrackBlobs(const std::uint8_t* g, int w, int h, const PinholeCamera& cam, const Pose& prior);
  std::vector<PredictedDisc> PredictDiscs(const PinholeCamera& cam, const Pose& prior,
                                          Rect* bb) const;
  int TrackingThreshold(const std::uint8_t* g, int w, const Rect& bb) const;
  bool RefineAtPrediction(const std::uint8_t* g, int w, int h, int thr, const PredictedDisc& p,
                          Blob* b) const;
  Detection AssignDiscs(const std::vector<Blob>& blobs, const PinholeCamera& cam,
                        const Pose* prior) const;
  std::vector<Hypothesis> Hypotheses(const std::vector<Blob>& bl, const PinholeCamera& cam,
                                     const Pose* prior) const;
  Hypothesis Match(const std::vector<Blob>& bl, const Eigen::Matrix3d& H,
                   double scale_px_per_m) const;
  int NearestPlausibleBlob(const std::vector<Blob>& bl, const std::vector<char>& used,
                           const Eigen::Matrix3d& H, double gate, const TargetFeature& tf,
                           double* d2) const;
  std::array<Eigen::Vector2d, 4> CornerQuadT() const;
  void AddQuadrilateralHypotheses(const std::vector<Blob>& bl, const std::vector<int>& pool,
                                  std::vector<Hypothesis>* hyps) const;
  bool AnyWithAllCorners(const std::vector<Hypothesis>& hyps) const;
  void AddThreeCornerHypotheses(const std::vector<Blob>& bl, const std::vector<int>& pool,
                                std::vector<Hypothesis>* hyps) const;
  void AddThreeCornerFits(const std::vector<Blob>& bl, const std::array<int, 3>& t3,
                          std::vector<Hypothesis>* hyps) const;
  double MatchedShapeMismatch(const std::vector<Blob>& bl, const Hypothesis& hyp,
                              const Eigen::Matrix2d& J) const;
  int ResolveTies(const std::vector<Hypothesis>& hyps, int bi, Detection* d) const;
  void AssignFromHypothesis(const std::vector<Blob>& bl, const Hypothesis& h, Detection* d) const;
  std::vector<cv::Point2f> CornerSeeds(const cv::Mat& mat, const PinholeCamera& cam,
                                       const Pose* prior, Detection* d) const;
  bool OrderByColour(const cv::Mat& mat, std::vector<cv::Point2f>* pts) const;
  bool TrackedAstray(const std::vector<cv::Point2f>& seeds, const Detection& d) const;
  bool FindNearPrediction(const cv::Mat& mat, const std::vector<cv::Point2f>& predicted,
                          std::vector<cv::Point2f>* pts) const;
  void RefineCorners(const cv::Mat& mat, const std::vector<cv::Point2f>& pts, Detection* d) const;
  Detection DetectCorners(const Image8& im, const std::uint8_t* g, const PinholeCamera& cam,
                          const Pose* prior);
};

TargetDetector::TargetDetector(const PlanarTarget& target, const DetectorOptions& options)
    : impl_(std::make_unique<Impl>()) {
  Impl& m = *impl_;
  m.target = target;
  m.options = options;
  m.options_problem = options.Validate();
  if (m.options_problem.empty() && options.smooth_above_sigma > 0.0) m.MakeSmoothKernel();
  m.corners = !target.features.empty() && target.features[0].kind == FeatureKind::kCorner;
  if (!target.features.empty()) {
    const auto pick = [&](auto score) {
      int best = 0;
      for (std::size_t i = 1; i < target.features.size(); ++i) {
        if (score(target.features[i].p_TF_T) > score(target.features[best].p_TF_T)) {
          best = static_cast<int>(i);
        }
      }
      return best;
    };
    m.corner_index[0] = pick([](const Eigen::Vector3d& p) { return -p.x() - p.y(); });
    m.corner_index[1] = pick([](const Eigen::Vector3d& p) { return p.x() - p.y(); });
    m.corner_index[2] = pick([](const Eigen::Vector3d& p) { return p.x() + p.y(); });
    m.corner_index[3] = pick([](const Eigen::Vector3d& p) { return -p.x() + p.y(); });
    std::array<Eigen::Vector2d, 4> q;
    for (int i = 0; i < 4; ++i) q[i] = target.features[m.corner_index[i]].p_TF_T.head<2>();
    m.corner_orientation = SignedArea(q) >= 0 ? 1.0 : -1.0;
  }
  std::vector<Eigen::Vector2d> all;
  for (const auto& f : target.features) all.push_back(f.p_TF_T.head<2>());
  for (const auto& f : target.markers) all.push_back(f.p_TF_T.head<2>());
  m.min_spacing_T = std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i < all.size(); ++i) {
    for (std::size_t j = i + 1; j < all.size(); ++j) {
      m.min_spacing_T = std::min(m.min_spacing_T, (all[i] - all[j]).norm());
    }
  }
  if (!std::isfinite(m.min_spacing_T)) m.min_spacing_T = 0.01;
}

TargetDetector::~TargetDetector() = default;

const std::uint8_t* TargetDetector::Impl::Gray(const Image8& im) {
  if (im.channels == 1) return im.data.data();
  const std::size_t n = static_cast<std::size_t>(im.width) * im.height;
  gray.resize(n);
  for (std::size_t i = 0; i < n; ++i) {
    const std::uint8_t* p = im.data.data() + i * im.channels;
    gray[i] = static_cast<std::uint8_t>((299 * p[0] + 587 * p[1] + 114 * p[2] + 500) / 1000);
  }
  return gray.data();
}

namespace {

// The frame's noise as a Gaussian σ in gray levels: the median absolute difference of
// horizontal neighbours, every other pair on every 16th row (about 10^4 pairs on 640×480:
// ~5 µs; robust to the few edge pixels), / (0.6745 √2).
double NoiseSigma(const std::uint8_t* g, int w, int h) {
  int hist[256] = {0};
  int n = 0;
  for (int y = 0; y < h; y += 16) {
    const std::uint8_t* row = g + static_cast<std::size_t>(y) * w;
    for (int x = 1; x < w; x += 2) {
      ++hist[std::abs(int{row[x]} - int{row[x - 1]})];
      ++n;
    }
  }
  int acc = 0, median = 0;
  while (median < 255 && (acc += hist[median]) * 2 < n) ++median;
  return median / (0.6745 * std::sqrt(2.0));
}

}  // namespace

// The integer weights of a Gaussian of options.smooth_sigma_px summing to 2^12, and what
// white noise keeps of its σ² through them separably (Σk² / 2^24 per axis), once.
void TargetDetector::Impl::MakeSmoothKernel() {
  const double s = options.smooth_sigma_px;
  const int r = static_cast<int>(std::ceil(3.0 * s));
  std::vector<int>& k = smooth_kernel;
  k.assign(2 * r + 1, 0);
  double total = 0.0;
  for (int i = -r; i <= r; ++i) total += std::exp(-0.5 * i * i / (s * s));
  int sum = 0;
  for (int i = -r; i <= r; ++i) {
    k[i + r] = static_cast<int>(std::lround(4096.0 * std::exp(-0.5 * i * i / (s * s)) / total));
    sum += k[i + r];
  }
  k[r] += 4096 - sum;  // exactly 2^12
  double k2 = 0.0;
  for (int ki : k) k2 += static_cast<double>(ki) * ki;
  smooth_noise_scale = 4096.0 * 4096.0 / k2;
}

// A separable Gaussian of options.smooth_sigma_px (integer weights summing to 2^12, edges
// clamped) when the frame is noisier than options.smooth_above_sigma; else g itself.
const std::uint8_t* TargetDetector::Impl::Denoise(const std::uint8_t* g, int w, int h) {
  noise_scale = 1.0;
  if (options.smooth_above_sigma <= 0.0 || NoiseSigma(g, w, h) <= options.smooth_above_sigma) {
    return g;
  }
  const std::vector<int>& k = smooth_kernel;
  const int r = static_cast<int>(k.size() / 2);
  noise_scale = smooth_noise_scale;
  const std::size_t n = static_cast<std::size_t>(w) * h;
  smooth_rows.resize(n);
  smooth.resize(n);
  smooth_acc.resize(w);
  // Rows: 8-bit in, 8.4 fixed point out (2^12 / 2^8); clamped taps only near the edges so
  // that the interior loops vectorise.
  for (int y = 0; y < h; ++y) {
    const std::uint8_t* in = g + static_cast<std::size_t>(y) * w;
    std::uint16_t* out = smooth_rows.data() + static_cast<std::size_t>(y) * w;
    const auto at = [&](int x) {
      int acc = 0;
      for (int i = -r; i <= r; ++i) acc += k[i + r] * in[std::clamp(x + i, 0, w - 1)];
      return static_cast<std::uint16_t>((acc + 128) >> 8);
    };
    for (int x = 0; x < std::min(r, w); ++x) out[x] = at(x);
    for (int x = r; x < w - r; ++x) {
      int acc = 0;
      for (int i = -r; i <= r; ++i) acc += k[i + r] * in[x + i];
      out[x] = static_cast<std::uint16_t>((acc + 128) >> 8);
    }
    for (int x = std::max(r, w - r); x < w; ++x) out[x] = at(x);
  }
  // Columns: whole rows at a time into an int32 row, 8.4 in, 8-bit out.
  int* acc = smooth_acc.data();
  for (int y = 0; y < h; ++y) {
    std::fill(acc, acc + w, 0);
    for (int i = -r; i <= r; ++i) {
      const std::uint16_t* in =
          smooth_rows.data() + static_cast<std::size_t>(std::clamp(y + i, 0, h - 1)) * w;
      const int ki = k[i + r];
      for (int x = 0; x < w; ++x) acc[x] += ki * in[x];
    }
    std::uint8_t* out = smooth.data() + static_cast<std::size_t>(y) * w;
    for (int x = 0; x < w; ++x) {
      out[x] = static_cast<std::uint8_t>(std::min(255, (acc[x] + (1 << 15)) >> 16));
    }
  }
  return smooth.data();
}

namespace {

// The darkest pixel below thr in the central third of gb (at least one pixel), as an index
// into gb; -1 if none.
int DarkestSeed(const std::uint8_t* g, int w, const Rect& gb, int thr) {
  const int bw = gb.x1 - gb.x0, bh = gb.y1 - gb.y0;
  int seed = -1, darkest = thr;
  const int qx0 = gb.x0 + bw / 3, qx1 = gb.x1 - bw / 3, qy0 = gb.y0 + bh / 3, qy1 = gb.y1 - bh / 3;
  for (int y = qy0; y < std::max(qy1, qy0 + 1); ++y) {
    for (int x = qx0; x < std::max(qx1, qx0 + 1); ++x) {
      if (g[y * w + x] < darkest) {
        darkest = g[y * w + x];
        seed = (y - gb.y0) * bw + (x - gb.x0);
      }
    }
  }
  return seed;
}

// The binary ellipse (semi-axes 2√λ of the second moments S) grown by 3 px for the blurred
// edge; the rim is the next 1.5 px.
GrayWindow WindowFor(const Eigen::Matrix2d& S) {
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d> es(S);
  const Eigen::Vector2d lam = es.eigenvalues().cwiseMax(1e-6);
  const Eigen::Vector2d e1 = es.eigenvectors().col(0), e2 = es.eigenvectors().col(1);
  const double A = 2.0 * std::sqrt(lam(0)) + 3.0, B = 2.0 * std::sqrt(lam(1)) + 3.0;
  const double Ar = A + 1.5, Br = B + 1.5;
  GrayWindow win;
  win.hx = std::sqrt(Ar * Ar * e1.x() * e1.x() + Br * Br * e2.x() * e2.x()) + 1.0;
  win.hy = std::sqrt(Ar * Ar * e1.y() * e1.y() + Br * Br * e2.y() * e2.y()) + 1.0;
  win.Mw = e1 * e1.transpose() / (A * A) + e2 * e2.transpose() / (B * B);
  win.Mr = e1 * e1.transpose() / (Ar * Ar) + e2 * e2.transpose() / (Br * Br);
  const double Ae = A - 3.0, Be = B - 3.0;
  win.Me = e1 * e1.transpose() / (Ae * Ae) + e2 * e2.transpose() / (Be * Be);
  return win;
}

// Pixel columns [x0, x1] of row offset dy (from centre cx) inside dᵀ M d <= 1.
void RowSpan(const Eigen::Matrix2d& M, double cx, double dy, int* x0, int* x1) {
  const double disc = M(0, 1) * M(0, 1) * dy * dy - M(0, 0) * (M(1, 1) * dy * dy - 1.0);
  if (disc < 0.0) {
    *x0 = 1;
    *x1 = 0;
    return;
  }
  const double r = std::sqrt(disc), m = -M(0, 1) * dy;
  *x0 = static_cast<int>(std::ceil(cx + (m - r) / M(0, 0)));
  *x1 = static_cast<int>(std::floor(cx + (m + r) / M(0, 0)));
}

// The centre's noise model (below the smoothing switch). The frame is taken as
// I = clip(round(μ + n), 0, 255), n ~ N(0, σ²) (the renderer's additive noise; the paper at
// 255 and the ink at 0 are clipped). The weighted centroid is linear in the weights
// w = clamp((paper − I)/contrast, 0, 1), so Var(c) = Σ (x − c)² Var(w) / (Σw)² with each
// pixel's Var(w) the variance of a normal clamped to [ink, paper] (+ 1/12 for the rounding
// where it is not clamped) at that pixel's noise-free level μ. μ is read from the blob's
// own radial profile: the window's pixels in bins of signed distance to the binary ellipse,
// each bin's mean gray inverted through the clip.

double NormalPdf(double z) { return 0.3989422804014327 * std::exp(-0.5 * z * z); }
double NormalCdf(double z) { return 0.5 * std::erfc(-z * M_SQRT1_2); }

// Φ⁻¹(p) for p in (0, 1): Abramowitz–Stegun 26.2.23, then two Newton steps.
double NormalQuantile(double p) {
  const double q = std::min(p, 1.0 - p), t = std::sqrt(-2.0 * std::log(q));
  double z = t - (2.515517 + t * (0.802853 + t * 0.010328)) /
                     (1.0 + t * (1.432788 + t * (0.189269 + t * 0.001308)));
  if (p < 0.5) z = -z;
  for (int i = 0; i < 2; ++i) z -= (NormalCdf(z) - p) / std::max(NormalPdf(z), 1e-300);
  return z;
}

// The gray noise σ before the clip at 255, from the rim's histogram (n pixels; `noise` their
// standard deviation). Unclipped: the standard deviation less the rounding's 1/12. Clipped:
// the upper tail's cumulative fractions G_k = P(I >= k) are those of the unclipped normal,
// Φ((μ + 0.5 − k)/σ), for every k <= 255 (the clip and the rounding are exact there), so
// k − 0.5 = μ − σ Φ⁻¹(G_k): a weighted straight-line fit over the levels with
// 0.02 <= G_k <= 0.98. With one such level (σ below ~0.8), the paper is taken at 255 itself.
double CensoredSigma(const std::array<int, 256>& hist, int n, double noise) {
  const double unclipped = std::sqrt(std::max(0.0, noise * noise - 1.0 / 12.0));
  const double g255 = static_cast<double>(hist[255]) / n;
  if (g255 < 0.02) return unclipped;
  double sw = 0, sz = 0, sk = 0, szz = 0, szk = 0;
  int points = 0, acc = 0;
  for (int k = 255; k > 0; --k) {
    acc += hist[k];
    const double G = static_cast<double>(acc) / n;
    if (G > 0.98) break;
    const double z = NormalQuantile(1.0 - G), pz = NormalPdf(z);
    const double wt = pz * pz / (G * (1.0 - G));  // 1 / Var(z) × n
    sw += wt;
    sz += wt * z;
    sk += wt * (k - 0.5);
    szz += wt * z * z;
    szk += wt * z * (k - 0.5);
    ++points;
  }
  if (points >= 2) {
    const double den = sw * szz - sz * sz;
    if (den > 0.0) return std::max(0.0, (sw * szk - sz * sk) / den);
  }
  if (points == 1 && g255 > 0.5) return -0.5 / NormalQuantile(1.0 - g255);
  return unclipped;
}

// Mean and variance of clamp(X, a, b), X ~ N(mu, s²), and P(a < X < b).
struct Clamped {
  double mean = 0.0, var = 0.0, inside = 0.0;
};
Clamped ClampedNormal(double mu, double s, double a, double b) {
  const double al = (a - mu) / s, be = (b - mu) / s;
  const double Fa = NormalCdf(al), Fb = NormalCdf(be), fa = NormalPdf(al), fb = NormalPdf(be);
  Clamped r;
  r.inside = Fb - Fa;
  // Moments of the unclamped part about mu: ∫ σz φ and ∫ σ²z² φ over [al, be].
  const double m1 = s * (fa - fb), m2 = s * s * (r.inside + al * fa - be * fb);
  const double da = a - mu, db = b - mu;  // the clamped masses, about mu
  const double e1 = da * Fa + db * (1.0 - Fb) + m1;
  const double e2 = da * da * Fa + db * db * (1.0 - Fb) + m2;
  r.mean = mu + e1;
  r.var = std::max(0.0, e2 - e1 * e1);
  return r;
}

// The noise-free level μ whose clipped mean E[clamp(X, 0, 255)] is m (Newton from m, kept
// within 4σ beyond the clip levels).
double UnclippedLevel(double m, double s) {
  if (m > 6.0 * s && m < 255.0 - 6.0 * s) return m;  // the clip is out of reach
  const double lo = -4.0 * s, hi = 255.0 + 4.0 * s;
  double mu = std::clamp(m, lo, hi);
  for (int i = 0; i < 8; ++i) {
    const Clamped c = ClampedNormal(mu, s, 0.0, 255.0);
    const double next = std::clamp(mu + (m - c.mean) / std::max(c.inside, 0.05), lo, hi);
    if (std::abs(next - mu) < 1e-3 * s) return next;
    mu = next;
  }
  return mu;
}

// Σ (x − c)(x − c)ᵀ Var(w) over the window at c (px², a 2 × 2), per the model above; s the
// noise σ, [ink, paper] the weight's linear range.
Eigen::Matrix2d WindowWeightVariance(const std::uint8_t* g, int w, const GrayWindow& win,
                                     const Eigen::Vector2d& c, int y_lo, int y_hi, double ink,
                                     double paper, double s) {
  constexpr int kBins = 32;       // signed distance to the binary ellipse, 0.25 px bins
  constexpr double kReach = 4.0;  // px; beyond ±kReach, the first and last bin
  std::array<double, kBins> cnt{}, sum{}, dxx{}, dxy{}, dyy{};
  for (int y = y_lo; y <= y_hi; ++y) {
    const std::uint8_t* row = g + y * w;
    const double dy = y - c.y();
    int x0, x1;
    RowSpan(win.Mw, c.x(), dy, &x0, &x1);
    for (int x = x0; x <= x1; ++x) {
      const Eigen::Vector2d d(x - c.x(), dy);
      const Eigen::Vector2d md = win.Me * d;
      const double rho = std::sqrt(std::max(0.0, d.dot(md))), grad = md.norm();
      const double dist = grad > 0.0 ? (rho - 1.0) * rho / grad : -kReach;
      const int k = std::clamp(static_cast<int>(std::floor((dist + kReach) * 4.0)), 0, kBins - 1);
      cnt[k] += 1.0;
      sum[k] += row[x];
      dxx[k] += d.x() * d.x();
      dxy[k] += d.x() * d.y();
      dyy[k] += d.y() * d.y();
    }
  }
  Eigen::Matrix2d total = Eigen::Matrix2d::Zero();
  for (int k = 0; k < kBins; ++k) {
    if (cnt[k] == 0.0) continue;
    const double mu = UnclippedLevel(sum[k] / cnt[k], s);
    const Clamped cl = ClampedNormal(mu, s, ink, paper);
    const double v = cl.var + cl.inside / 12.0;
    total(0, 0) += dxx[k] * v;
    total(0, 1) += dxy[k] * v;
    total(1, 1) += dyy[k] * v;
  }
  total(1, 0) = total(0, 1);
  return total;
}

// The rim of the window at c over rows [y_lo, y_hi]; false if a rim pixel is dark (the blob
// is not isolated) or the rim has too few pixels.
bool MeasureRim(const std::uint8_t* g, int w, int thr, const GrayWindow& win,
                const Eigen::Vector2d& c, int y_lo, int y_hi, Rim* rim) {
  double s = 0.0, s2 = 0.0;
  int n = 0, ink = 255;
  std::array<int, 256> hist{};
  for (int y = y_lo; y <= y_hi; ++y) {
    const std::uint8_t* row = g + y * w;
    const double dy = y - c.y();
    int ro0, ro1, ri0, ri1;
    RowSpan(win.Mr, c.x(), dy, &ro0, &ro1);
    RowSpan(win.Mw, c.x(), dy, &ri0, &ri1);
    if (ri0 > ri1) ri0 = ri1 = ro1 + 1;  // no window pixel on this row
    for (int x = ro0; x <= ro1; ++x) {
      if (x == ri0 && ri0 <= ri1) {
        for (int k = ri0; k <= ri1; ++k) ink = std::min<int>(ink, row[k]);
        x = ri1;
        continue;
      }
      const int v = row[x];
      if (v < thr) return false;
      s += v;
      s2 += static_cast<double>(v) * v;
      ++hist[v];
      ++n;
    }
  }
  if (n < 8) return false;
  rim->paper = s / n;
  rim->noise = std::sqrt(std::max(0.0, s2 / n - rim->paper * rim->paper));
  rim->sigma = CensoredSigma(hist, n, rim->noise);
  rim->ink = ink;
  return true;
}

// Window sums about the pixel (cx, cy) for the weight w = clamp((paper − I)·inv, 0, 1).
WindowSums SumWindow(const std::uint8_t* g, int w, const Eigen::Matrix2d& Mw,
                     const Eigen::Vector2d& c, int cx, int cy, int y_lo, int y_hi, double paper,
                     double inv) {
  // Weight per gray level (LUT). lin: 1 where the weight is in its linear range (the
  // pixels whose noise moves the centre), for the centre's σ.
  double lut[256], lin[256];
  for (int v = 0; v < 256; ++v) {
    const double u = (paper - v) * inv;
    lut[v] = std::clamp(u, 0.0, 1.0);
    lin[v] = u > 0.0 && u < 1.0 ? 1.0 : 0.0;
  }
  WindowSums s;
  for (int y = y_lo; y <= y_hi; ++y) {
    const std::uint8_t* row = g + y * w;
    int x0, x1;
    RowSpan(Mw, c.x(), y - c.y(), &x0, &x1);
    const double dy = y - cy;
    double rw = 0, rx = 0, rxx = 0, qn = 0, qx = 0, qxx = 0;
    for (int x = x0; x <= x1; ++x) {
      const double wt = lut[row[x]], l = lin[row[x]];
      const double dx = x - cx;
      rw += wt;
      rx += wt * dx;
      rxx += wt * dx * dx;
      qn += l;
      qx += l * dx;
      qxx += l * dx * dx;
    }
    s.sw += rw;
    s.sx += rx;
    s.sxx += rxx;
    s.sy += rw * dy;
    s.syy += rw * dy * dy;
    s.sxy += rx * dy;
    s.ln += qn;
    s.lx += qx;
    s.lxx += qxx;
    s.ly += qn * dy;
    s.lyy += qn * dy * dy;
    s.lxy += qx * dy;
  }
  return s;
}

}  // namespace

bool TargetDetector::Impl::Refine(const std::uint8_t* g, int w, int h, int thr, Rect box,
                                  Blob* b) const {
  BinaryBlob bin;
  if (!FillDarkBlob(g, w, h, thr, box, &bin)) return false;
  const GrayWindow win = WindowFor(bin.S);
  Eigen::Vector2d c = bin.centre;
  for (int pass = 0; pass < 2; ++pass) {
    double moved = 0.0;
    if (!GrayPass(g, w, h, thr, win, &c, b, &moved)) return false;
    // A second pass re-centres the window when the first moved the centre noticeably.
    if (moved < 0.1) break;
  }
  return PlausibleShape(bin, *b);
}

// The blob's own dark pixels: flood fill (4-connected, value < thr) from the darkest pixel of
// the box's central part, inside the box grown by 2 px. A fill that reaches the grown box's
// border is not an isolated blob (or is cut by the image border).
bool TargetDetector::Impl::FillDarkBlob(const std::uint8_t* g, int w, int h, int thr,
                                        const Rect& box, BinaryBlob* bin) const {
  const Rect gb{box.x0 - 2, box.y0 - 2, box.x1 + 2, box.y1 + 2};
  if (gb.x0 < 0 || gb.y0 < 0 || gb.x1 > w || gb.y1 > h) return false;
  const int bw = gb.x1 - gb.x0, bh = gb.y1 - gb.y0;
  if (bw < 3 || bh < 3) return false;
  const int seed = DarkestSeed(g, w, gb, thr);
  if (seed < 0) return false;
  fill_mark.assign(static_cast<std::size_t>(bw) * bh, 0);
  fill_stack.clear();
  fill_stack.push_back(seed);
  fill_mark[seed] = 1;
  double n0 = 0, sx0 = 0, sy0 = 0, xx0 = 0, yy0 = 0, xy0 = 0;
  while (!fill_stack.empty()) {
    const int k = fill_stack.back();
    fill_stack.pop_back();
    const int lx = k % bw, ly = k / bw;
    if (lx == 0 || ly == 0 || lx == bw - 1 || ly == bh - 1) return false;  // not isolated
    n0 += 1;
    sx0 += lx;
    sy0 += ly;
    xx0 += static_cast<double>(lx) * lx;
    yy0 += static_cast<double>(ly) * ly;
    xy0 += static_cast<double>(lx) * ly;
    for (const int nb : {k - 1, k + 1, k - bw, k + bw}) {
      if (fill_mark[nb]) continue;
      const int nx = nb % bw, ny = nb / bw;
      if (g[(gb.y0 + ny) * w + gb.x0 + nx] >= thr) continue;
      fill_mark[nb] = 1;
      fill_stack.push_back(nb);
    }
  }
  if (n0 < 3) return false;
  const double mx0 = sx0 / n0, my0 = sy0 / n0;
  bin->n = n0;
  bin->centre = Eigen::Vector2d(gb.x0 + mx0, gb.y0 + my0);
  bin->S << xx0 / n0 - mx0 * mx0 + 1.0 / 12, xy0 / n0 - mx0 * my0, xy0 / n0 - mx0 * my0,
      yy0 / n0 - my0 * my0 + 1.0 / 12;
  return true;
}

// Gray-weighted moments in the window centred at *c: the blob's centre (*c moves there, by
// *moved px), area, moments, levels and centre σ; false if the blob is rejected.
bool TargetDetector::Impl::GrayPass(const std::uint8_t* g, int w, int h, int thr,
                                    const GrayWindow& win, Eigen::Vector2d* c, Blob* b,
                                    double* moved) const {
  const int x_lo = static_cast<int>(std::floor(c->x() - win.hx));
  const int x_hi = static_cast<int>(std::ceil(c->x() + win.hx));
  const int y_lo = static_cast<int>(std::floor(c->y() - win.hy));
  const int y_hi = static_cast<int>(std::ceil(c->y() + win.hy));
  if (x_lo < 0 || y_lo < 0 || x_hi >= w || y_hi >= h) return false;  // cut by the border
  Rim rim;
  if (!MeasureRim(g, w, thr, win, *c, y_lo, y_hi, &rim)) return false;
  const double contrast = rim.paper - rim.ink;
  if (contrast < options.min_contrast) return false;
  const double inv = 1.0 / contrast;
  const int cx = static_cast<int>(std::lround(c->x())), cy = static_cast<int>(std::lround(c->y()));
  const WindowSums s = SumWindow(g, w, win.Mw, *c, cx, cy, y_lo, y_hi, rim.paper, inv);
  if (!(s.sw > 0.0)) return false;
  const double mx = s.sx / s.sw, my = s.sy / s.sw;
  *moved = (Eigen::Vector2d(cx + mx, cy + my) - *c).norm();
  *c = Eigen::Vector2d(cx + mx, cy + my);
  b->centre = *c;
  b->area_px = s.sw;
  b->cov << s.sxx / s.sw - mx * mx, s.sxy / s.sw - mx * my, s.sxy / s.sw - mx * my,
      s.syy / s.sw - my * my;
  b->ink = rim.ink;
  b->paper = rim.paper;
  b->cov_px = CentreCovariance(g, w, win, *c, y_lo, y_hi, rim, s, mx, my);
  b->sigma_px = std::sqrt(0.5 * b->cov_px.trace());
  return true;
}

// The centre's covariance (px², 2 × 2: the centre noise is anisotropic, larger along the
// imaged ellipse's major axis). As rendered (below the smoothing switch): the clipped-noise
// model of WindowWeightVariance with the rim's σ before the clip. Smoothed: the frame's
// noise (the rim's, × noise_scale) through the linear part of the weights,
// Σ = σ_g² Σ_lin (x − c)(x − c)ᵀ / (contrast · Σw)². Either way with sigma_floor_px² I added
// (the rendering's own error).
Eigen::Matrix2d TargetDetector::Impl::CentreCovariance(const std::uint8_t* g, int w,
                                                       const GrayWindow& win,
                                                       const Eigen::Vector2d& c, int y_lo, int y_hi,
                                                       const Rim& rim, const WindowSums& s,
                                                       double mx, double my) const {
  const double contrast = rim.paper - rim.ink,
               floor2 = options.sigma_floor_px * options.sigma_floor_px;
  const Eigen::Matrix2d floor = floor2 * Eigen::Matrix2d::Identity();
  if (noise_scale == 1.0) {
    if (!(rim.sigma > 1e-3)) return floor;
    const Eigen::Matrix2d v =
        WindowWeightVariance(g, w, win, c, y_lo, y_hi, rim.ink, rim.paper, rim.sigma);
    return v / (contrast * contrast * s.sw * s.sw) + floor;
  }
  // About the centre (mx, my) from the sums about the pixel (cx, cy).
  Eigen::Matrix2d e;
  e(0, 0) = std::max(0.0, s.lxx - 2.0 * mx * s.lx + mx * mx * s.ln);
  e(1, 1) = std::max(0.0, s.lyy - 2.0 * my * s.ly + my * my * s.ln);
  e(0, 1) = e(1, 0) = s.lxy - mx * s.ly - my * s.lx + mx * my * s.ln;
  const double sc = rim.noise * noise_scale / (contrast * s.sw);
  return sc * sc * e + floor;
}

// Shape: the filled pixels against the ellipse of their own second moments (binary, so
// gray-level noise in the window margin does not enter; it would inflate the weighted
// moments of small blobs such as the orientation dot). Size: the weighted area.
bool TargetDetector::Impl::PlausibleShape(const BinaryBlob& bin, const Blob& b) const {
  const double det = bin.S.determinant();
  if (!(det > 0.0) || !(b.cov.determinant() > 0.0)) return false;
  const double ellipse_area = 4.0 * M_PI * std::sqrt(det);
  if (std::abs(bin.n / ellipse_area - 1.0) > options.max_shape_error) return false;
  const double req = std::sqrt(b.area_px / M_PI);
  return req >= options.min_radius_px && req <= options.max_radius_px;
}

// The dark/light threshold of a scan: options.threshold, or Otsu's on the samples.
int TargetDetector::Impl::SampleThreshold(const std::uint8_t* g, int w,
                                          const SampleGrid& grid) const {
  int thr = options.threshold;
  if (thr < 0) {
    int hist[256] = {0};
    for (int j = 0; j < grid.ny; ++j) {
      const std::uint8_t* row = g + grid.Y(j) * w;
      for (int i = 0; i < grid.nx; ++i) ++hist[row[grid.X(i)]];
    }
    thr = Otsu(hist, grid.nx * grid.ny) + 1;  // dark: value < thr
  }
  return thr;
}

// Runs of dark samples (value < thr) per sample row, each its own union-find root.
void TargetDetector::Impl::FindDarkRuns(const std::uint8_t* g, int w, const SampleGrid& grid,
                                        int thr) {
  const int nx = grid.nx, ny = grid.ny;
  runs.clear();
  row_start.assign(static_cast<std::size_t>(ny) + 1, 0);
  for (int j = 0; j < ny; ++j) {
    row_start[j] = static_cast<int>(runs.size());
    const std::uint8_t* row = g + grid.Y(j) * w;
    int i = 0;
    while (i < nx) {
      while (i < nx && row[grid.X(i)] >= thr) ++i;
      if (i >= nx) break;
      const int i0 = i;
      while (i < nx && row[grid.X(i)] < thr) ++i;
      const int id = static_cast<int>(runs.size());
      runs.push_back({i0, i - 1, j, id});
    }
  }
  row_start[ny] = static_cast<int>(runs.size());
}

// The root of run a's set (path halving).
int TargetDetector::Impl::RunRoot(int a) {
  while (runs[a].parent != a) {
    runs[a].parent = runs[runs[a].parent].parent;
    a = runs[a].parent;
  }
  return a;
}

// Joins the runs that touch across neighbouring sample rows (8-connectivity).
void TargetDetector::Impl::JoinRuns(int ny) {
  for (int j = 1; j < ny; ++j) {
    int p = row_start[j - 1];
    for (int q = row_start[j]; q < row_start[j + 1]; ++q) {
      while (p < row_start[j] && runs[p].i1 + 1 < runs[q].i0) ++p;
      for (int k = p; k < row_start[j] && runs[k].i0 <= runs[q].i1 + 1; ++k) {
        const int a = RunRoot(k), b = RunRoot(q);
        if (a != b) runs[std::max(a, b)].parent = std::min(a, b);
      }
    }
  }
}

// The joined runs' components: sample bounding boxes and sample counts.
void TargetDetector::Impl::CollectComponents(int nx, int ny) {
  comps.clear();
  comp_of.assign(runs.size(), -1);
  for (int k = 0; k < static_cast<int>(runs.size()); ++k) {
    const int root = RunRoot(k);
    if (comp_of[root] < 0) {
      comp_of[root] = static_cast<int>(comps.size());
      comps.push_back({nx, -1, ny, -1, 0});
    }
    Comp& c = comps[comp_of[root]];
    c.imin = std::min(c.imin, runs[k].i0);
    c.imax = std::max(c.imax, runs[k].i1);
    c.jmin = std::min(c.jmin, runs[k].j);
    c.jmax = std::max(c.jmax, runs[k].j);
    c.count += runs[k].i1 - runs[k].i0 + 1;
  }
}

void TargetDetector::Impl::Scan(const std::uint8_t* g, int w, int h, const Rect& r0,
                                std::vector<Blob>* out) {
  const Rect r{std::max(0, r0.x0), std::max(0, r0.y0), std::min(w, r0.x1), std::min(h, r0.y1)};
  const int s = options.seed_stride;
  const int nx = (r.x1 - r.x0 - s / 2 + s - 1) / s, ny = (r.y1 - r.y0 - s / 2 + s - 1) / s;
  if (nx < 2 || ny < 2) return;
  const SampleGrid grid{r.x0, r.y0, s, nx, ny};
  const int thr = SampleThreshold(g, w, grid);
  FindDarkRuns(g, w, grid, thr);
  JoinRuns(ny);
  CollectComponents(nx, ny);
  const int max_samples =
      static_cast<int>(M_PI * options.max_radius_px * options.max_radius_px / (s * s)) + 4;
  for (const Comp& cc : comps) {
    const int imin = cc.imin, imax = cc.imax, jmin = cc.jmin, jmax = cc.jmax, count = cc.count;
    if (count > max_samples) continue;
    if (imin == 0 || jmin == 0 || imax == nx - 1 || jmax == ny - 1) continue;  // window edge
    Blob b;
    const Rect box{grid.X(imin) - s, grid.Y(jmin) - s, grid.X(imax) + s + 1, grid.Y(jmax) + s + 1};
    if (Refine(g, w, h, thr, box, &b)) out->push_back(b);
  }
}

std::vector<Blob> TargetDetector::FindBlobs(const Image8& image) {
  std::vector<Blob> out;
  if (image.width <= 0 || image.height <= 0 ||
      image.data.size() < static_cast<std::size_t>(image.width) * image.height * image.channels) {
    return out;
  }
  const std::uint8_t* g = impl_->Gray(image);
  impl_->Scan(g, image.width, image.height, Rect{0, 0, image.width, image.height}, &out);
  return out;
}

namespace {

// More features matched, then more markers.
bool MoreMatches(const Hypothesis& a, const Hypothesis& b) {
  return a.nfeat != b.nfeat ? a.nfeat > b.nfeat : a.nmark > b.nmark;
}

// Within one family: counts, then shape (three corners) or residual (quadrilaterals, prior).
bool Better(const Hypothesis& a, const Hypothesis& b) {
  if (MoreMatches(a, b) || MoreMatches(b, a)) return MoreMatches(a, b);
  return a.shape >= 0.0 ? a.shape < b.shape : a.ss < b.ss;
}

// Quadrilateral (and prior) hypotheses rank by counts then residual; three-corner ones
// among themselves by counts then shape, and the best of those wins only with strictly
// higher counts (a quadrilateral explaining as much is exact where the affine map is not).
int BestHypothesis(const std::vector<Hypothesis>& hyps) {
  int bi = -1, b3 = -1;
  for (int k = 0; k < static_cast<int>(hyps.size()); ++k) {
    int& b = hyps[k].shape >= 0.0 ? b3 : bi;
    if (b < 0 || Better(hyps[k], hyps[b])) b = k;
  }
  if (bi < 0 || (b3 >= 0 && MoreMatches(hyps[b3], hyps[bi]))) bi = b3;
  return bi;
}

// Convex hull of the blob centres, simplified, as the pool of corner candidates.
std::vector<int> CornerCandidates(const std::vector<Blob>& bl) {
  std::vector<cv::Point2f> pts(bl.size());
  for (std::size_t k = 0; k < bl.size(); ++k) {
    pts[k] =
        cv::Point2f(static_cast<float>(bl[k].centre.x()), static_cast<float>(bl[k].centre.y()));
  }
  std::vector<int> hull_idx;
  cv::convexHull(pts, hull_idx, false, false);
  std::vector<int> pool;
  for (std::size_t a = 0; a < hull_idx.size(); ++a) {
    // Drop vertices that are nearly collinear with their neighbours (edge points).
    const auto& p0 = bl[hull_idx[(a + hull_idx.size() - 1) % hull_idx.size()]].centre;
    const auto& p1 = bl[hull_idx[a]].centre;
    const auto& p2 = bl[hull_idx[(a + 1) % hull_idx.size()]].centre;
    const double turn =
        std::abs(Cross(p1 - p0, p2 - p1)) / ((p1 - p0).norm() * (p2 - p1).norm() + 1e-12);
    if (turn > 0.05 || hull_idx.size() <= 4) pool.push_back(hull_idx[a]);
  }
  if (pool.size() > 12) pool.resize(12);
  return pool;
}

// The centres of the 4 blobs q in cyclic order: by angle about their centroid, orientation
// as in T (sign `orientation` of the signed area).
std::array<Eigen::Vector2d, 4> OrientedQuad(const std::vector<Blob>& bl, std::array<int, 4> q,
                                            double orientation) {
  Eigen::Vector2d m = Eigen::Vector2d::Zero();
  for (int k : q) m += bl[k].centre;
  m /= 4.0;
  std::sort(q.begin(), q.end(), [&](int i, int j) {
    const Eigen::Vector2d u = bl[i].centre - m, v = bl[j].centre - m;
    return std::atan2(u.y(), u.x()) < std::atan2(v.y(), v.x());
  });
  std::array<Eigen::Vector2d, 4> iq;
  for (int k = 0; k < 4; ++k) iq[k] = bl[q[k]].centre;
  if (SignedArea(iq) * orientation < 0) {
    std::reverse(q.begin(), q.end());
    for (int k = 0; k < 4; ++k) iq[k] = bl[q[k]].centre;
  }
  return iq;
}

// The outcome of the chosen assignment: kOk with ≥ 4 correspondences of which ≥ 3 features,
// unless already kAmbiguous; `partial` and its message where features are missing.
void SetAssignmentStatus(std::size_t nf, Detection* d) {
  if (d->status != Status::kAmbiguous) {
    if (d->features.size() + d->markers.size() < 4 || d->features.size() < 3) {
      d->status = d->features.empty() ? Status::kLost : Status::kTooFewFeatures;
    } else {
      d->status = Status::kOk;
    }
  }
  d->partial = !d->missing.empty();
  if (d->partial && d->message.empty()) {
    d->message = std::to_string(d->missing.size()) + " of " + std::to_string(nf) +
                 " features missing (occluded or out of view)";
  }
}

}  // namespace

// Assignment of blobs to discs; see the header.
Detection TargetDetector::Impl::AssignDiscs(const std::vector<Blob>& bl, const PinholeCamera& cam,
                                            const Pose* prior) const {
  Detection best;
  best.num_blobs = static_cast<int>(bl.size());
  best.used_prior = prior != nullptr;
  const std::size_t nf = target.features.size();
  const std::vector<Hypothesis> hyps = Hypotheses(bl, cam, prior);
  if (hyps.empty()) {
    best.status = Status::kLost;
    best.message = "target not found (" + std::to_string(bl.size()) + " blobs)";
    best.missing.resize(nf);
    for (std::size_t i = 0; i < nf; ++i) best.missing[i] = static_cast<int>(i);
    for (const auto& b : bl) best.spurious.push_back(b.centre);
    return best;
  }
  int bi = BestHypothesis(hyps);
  if (prior == nullptr) bi = ResolveTies(hyps, bi, &best);
  AssignFromHypothesis(bl, hyps[bi], &best);
  SetAssignmentStatus(nf, &best);
  return best;
}

// The prior's prediction, or (none) every corner quadrilateral of the hull and, where none
// found all four corners, the three-corner fits.
std::vector<Hypothesis> TargetDetector::Impl::Hypotheses(const std::vector<Blob>& bl,
                                                         const PinholeCamera& cam,
                                                         const Pose* prior) const {
  std::vector<Hypothesis> hyps;
  if (prior != nullptr) {
    const Eigen::Matrix3d H = PlaneToPixelHomography(*prior, cam);
    const double z = std::max(1e-6, prior->translation().z());
    hyps.push_back(Match(bl, H, cam.fx / z));
  } else if (bl.size() >= 4 && target.features.size() >= 4) {
    const std::vector<int> pool = CornerCandidates(bl);
    AddQuadrilateralHypotheses(bl, pool, &hyps);
    if (!AnyWithAllCorners(hyps) && !target.markers.empty()) {
      AddThreeCornerHypotheses(bl, pool, &hyps);
    }
  }
  return hyps;
}

// Match every feature and marker to its nearest unused plausible blob given the prediction
// H (plane of T to pixels).
Hypothesis TargetDetector::Impl::Match(const std::vector<Blob>& bl, const Eigen::Matrix3d& H,
                                       double scale_px_per_m) const {
  const std::size_t nf = target.features.size(), nm = target.markers.size();
  Hypothesis hyp;
  hyp.f.assign(nf, -1);
  hyp.mk.assign(nm, -1);
  std::vector<char> used(bl.size(), 0);
  const double gate = std::max(2.0, options.gate_fraction * min_spacing_T * scale_px_per_m);
  const auto take = [&](const TargetFeature& tf, int* slot) {
    double d2 = 0.0;
    const int k = NearestPlausibleBlob(bl, used, H, gate, tf, &d2);
    if (k < 0) return false;
    used[k] = 1;
    *slot = k;
    hyp.ss += d2;
    return true;
  };
  for (std::size_t i = 0; i < nf; ++i) hyp.nfeat += take(target.features[i], &hyp.f[i]);
  for (std::size_t i = 0; i < nm; ++i) hyp.nmark += take(target.markers[i], &hyp.mk[i]);
  hyp.x_dir_u = Apply(H, Eigen::Vector2d(0.01, 0.0)).x() - Apply(H, Eigen::Vector2d::Zero()).x();
  return hyp;
}

// The nearest unused blob within `gate` px of tf's prediction whose area fits the predicted
// one (any area for a point marker); -1 if none, else *d2 is its squared distance.
int TargetDetector::Impl::NearestPlausibleBlob(const std::vector<Blob>& bl,
                                               const std::vector<char>& used,
                                               const Eigen::Matrix3d& H, double gate,
                                               const TargetFeature& tf, double* d2) const {
  const Eigen::Vector2d p = Apply(H, tf.p_TF_T.head<2>());
  const double a_pred = M_PI * tf.radius_m * tf.radius_m * AreaScale(H, tf.p_TF_T.head<2>());
  int bi = -1;
  double bd = gate * gate;
  for (std::size_t k = 0; k < bl.size(); ++k) {
    if (used[k]) continue;
    const double d = (bl[k].centre - p).squaredNorm();
    if (d >= bd) continue;
    if (tf.radius_m > 0.0 && std::abs(std::log(bl[k].area_px / a_pred)) > options.size_tolerance) {
      continue;
    }
    bd = d;
    bi = static_cast<int>(k);
  }
  *d2 = bd;
  return bi;
}

// The target's outer corners (−,−)(+,−)(+,+)(−,+) on its plane.
std::array<Eigen::Vector2d, 4> TargetDetector::Impl::CornerQuadT() const {
  std::array<Eigen::Vector2d, 4> tq;
  for (int i = 0; i < 4; ++i) tq[i] = target.features[corner_index[i]].p_TF_T.head<2>();
  return tq;
}

// Every 4 blobs of the pool, in the 4 cyclic orders, mapped to the outer corners.
void TargetDetector::Impl::AddQuadrilateralHypotheses(const std::vector<Blob>& bl,
                                                      const std::vector<int>& pool,
                                                      std::vector<Hypothesis>* hyps) const {
  const std::array<Eigen::Vector2d, 4> tq = CornerQuadT();
  const int np = static_cast<int>(pool.size());
  for (int a = 0; a < np; ++a) {
    for (int b = a + 1; b < np; ++b) {
      for (int c = b + 1; c < np; ++c) {
        for (int d = c + 1; d < np; ++d) {
          const std::array<Eigen::Vector2d, 4> iq =
              OrientedQuad(bl, {pool[a], pool[b], pool[c], pool[d]}, corner_orientation);
          for (int shift = 0; shift < 4; ++shift) {
            std::array<Eigen::Vector2d, 4> rq;
            for (int k = 0; k < 4; ++k) rq[k] = iq[(k + shift) % 4];
            Eigen::Matrix3d H;
            if (!Homography4(tq, rq, &H)) continue;
            const double sc = std::sqrt(AreaScale(H, Eigen::Vector2d::Zero()));
            if (!std::isfinite(sc) || sc <= 0.0) continue;
            hyps->push_back(Match(bl, H, sc));
          }
        }
      }
    }
  }
}

bool TargetDetector::Impl::AnyWithAllCorners(const std::vector<Hypothesis>& hyps) const {
  bool corners_found = false;
  for (const Hypothesis& hq : hyps) {
    bool all = true;
    for (int c = 0; c < 4; ++c) all = all && hq.f[corner_index[c]] >= 0;
    corners_found = corners_found || all;
  }
  return corners_found;
}

// An outer corner hidden (occluded, out of view) with no prior leaves every quadrilateral
// one corner short. For targets with markers, hypotheses from 3 hull blobs at 3 of the 4
// corners: the affine map through them predicts the rest (off by a few px under
// perspective, well inside the gate). Three corners and a marker on an edge admit a mirror
// assignment that matches as well (the third blob next to the one or the other end of the
// marked edge); the blob shapes tell them apart, as each hypothesis predicts every
// ellipse's shape and a wrong one implies a steep tilt that the ellipses lack.
void TargetDetector::Impl::AddThreeCornerHypotheses(const std::vector<Blob>& bl,
                                                    const std::vector<int>& pool,
                                                    std::vector<Hypothesis>* hyps) const {
  const int np = static_cast<int>(pool.size());
  for (int a = 0; a < np; ++a) {
    for (int b = a + 1; b < np; ++b) {
      for (int c = b + 1; c < np; ++c) {
        std::array<int, 3> t3 = {pool[a], pool[b], pool[c]};
        if (Cross(bl[t3[1]].centre - bl[t3[0]].centre, bl[t3[2]].centre - bl[t3[0]].centre) *
                corner_orientation <
            0) {
          std::swap(t3[1], t3[2]);
        }
        AddThreeCornerFits(bl, t3, hyps);
      }
    }
  }
}

// The blobs t3 (in T's orientation) at each 3 of the 4 outer corners, in the 3 cyclic
// orders; kept where at least 3 features match.
void TargetDetector::Impl::AddThreeCornerFits(const std::vector<Blob>& bl,
                                              const std::array<int, 3>& t3,
                                              std::vector<Hypothesis>* hyps) const {
  const std::array<Eigen::Vector2d, 4> tq = CornerQuadT();
  for (int hidden = 0; hidden < 4; ++hidden) {
    std::array<Eigen::Vector2d, 3> tc;  // the other corners, in cyclic order
    for (int k = 0; k < 3; ++k) tc[k] = tq[(hidden + 1 + k) % 4];
    for (int shift = 0; shift < 3; ++shift) {
      std::array<Eigen::Vector2d, 3> ic;
      for (int k = 0; k < 3; ++k) ic[k] = bl[t3[(k + shift) % 3]].centre;
      Eigen::Matrix3d H;
      if (!Affine3(tc, ic, &H)) continue;
      const double sc = std::sqrt(AreaScale(H, Eigen::Vector2d::Zero()));
      Hypothesis hq = Match(bl, H, sc);
      if (hq.nfeat < 3) continue;
      hq.shape = MatchedShapeMismatch(bl, hq, H.topLeftCorner<2, 2>());
      hyps->push_back(hq);
    }
  }
}

// Summed EllipseShapeMismatch of the matched discs (features, and markers that are discs)
// against the affine map's Jacobian J.
double TargetDetector::Impl::MatchedShapeMismatch(const std::vector<Blob>& bl,
                                                  const Hypothesis& hyp,
                                                  const Eigen::Matrix2d& J) const {
  double shape = 0.0;
  for (std::size_t i = 0; i < target.features.size(); ++i) {
    if (hyp.f[i] >= 0) shape += EllipseShapeMismatch(bl[hyp.f[i]].cov, J);
  }
  for (std::size_t i = 0; i < target.markers.size(); ++i) {
    if (hyp.mk[i] >= 0 && target.markers[i].radius_m > 0.0) {
      shape += EllipseShapeMismatch(bl[hyp.mk[i]].cov, J);
    }
  }
  return shape;
}

// Ties: another assignment with the same counts that explains the blobs about as well, by
// residual (quadrilaterals: symmetric targets) or by shape (three corners: mirror). Marks d
// kAmbiguous or by_convention; returns the hypothesis to use.
int TargetDetector::Impl::ResolveTies(const std::vector<Hypothesis>& hyps, int bi,
                                      Detection* d) const {
  const std::size_t nf = target.features.size(), nm = target.markers.size();
  const Hypothesis& b = hyps[bi];
  const bool three = b.shape >= 0.0;
  const auto close = [&](const Hypothesis& k) {
    return three ? k.shape >= 0.0 && k.shape < kShapeRivalFactor * b.shape + kShapeRivalMargin
                 : k.ss <= 4.0 * b.ss + 4.0 * nf;
  };
  int rival = -1;
  for (int k = 0; k < static_cast<int>(hyps.size()); ++k) {
    if (k == bi || hyps[k].nfeat != b.nfeat || hyps[k].nmark != b.nmark) continue;
    if (hyps[k].f != b.f && close(hyps[k])) rival = k;
  }
  if (three) {
    if (rival >= 0 || b.nmark == 0) {
      d->status = Status::kAmbiguous;
      d->message = "one outer corner hidden: the assignment of the other three is ambiguous";
    }
  } else if (rival >= 0) {
    if (nm > 0 && b.nmark == 0) {
      d->status = Status::kAmbiguous;
      d->message = "the orientation marker was not found: assignment ambiguous";
    } else if (nm == 0) {
      d->by_convention = true;
      if (hyps[rival].x_dir_u > b.x_dir_u) return rival;
    }
  }
  return bi;
}

// The correspondences of hypothesis h (features in target order, then markers); the blobs
// it leaves are spurious and the features it leaves missing.
void TargetDetector::Impl::AssignFromHypothesis(const std::vector<Blob>& bl, const Hypothesis& h,
                                                Detection* d) const {
  std::vector<char> used(bl.size(), 0);
  for (std::size_t i = 0; i < target.features.size(); ++i) {
    if (h.f[i] < 0) {
      d->missing.push_back(static_cast<int>(i));
      continue;
    }
    used[h.f[i]] = 1;
    Correspondence c;
    c.p_T = target.features[i].p_TF_T;
    c.uv = bl[h.f[i]].centre;
    c.sigma_px = bl[h.f[i]].sigma_px;
    c.cov_px = bl[h.f[i]].cov_px;
    c.moments = bl[h.f[i]].cov;
    c.feature_index = static_cast<int>(i);
    d->features.push_back(c);
  }
  for (std::size_t i = 0; i < target.markers.size(); ++i) {
    if (h.mk[i] < 0) continue;
    used[h.mk[i]] = 1;
    Correspondence c;
    c.p_T = target.markers[i].p_TF_T;
    c.uv = bl[h.mk[i]].centre;
    c.sigma_px = bl[h.mk[i]].sigma_px;
    c.cov_px = bl[h.mk[i]].cov_px;
    if (target.markers[i].radius_m > 0.0) c.moments = bl[h.mk[i]].cov;
    c.feature_index = -1 - static_cast<int>(i);
    d->markers.push_back(c);
  }
  for (std::size_t k = 0; k < bl.size(); ++k) {
    if (!used[k]) d->spurious.push_back(bl[k].centre);
  }
}

// The corners' first guesses: the prior's projections, else OpenCV's chessboard search put
// in the target's order by convention; empty if there are none.
namespace {

// cv::findChessboardCorners on the frame smoothed by a Gaussian of 1 px (the corners it
// gives are only seeds: cornerSubPix refines them on the frame itself). On the frame as it
// is, gray noise of one or two levels already breaks the binarised squares of a tilted board
// into pieces (paper-dots' `tilted` pose: 38 of 50 frames not found at σ = 1); smoothed,
// none is lost up to σ = 32.
bool FindBoard(const cv::Mat& mat, const cv::Size& size, std::vector<cv::Point2f>* pts) {
  cv::Mat smooth;
  cv::GaussianBlur(mat, smooth, cv::Size(0, 0), 1.0);
  return cv::findChessboardCorners(smooth, size, *pts,
                                   cv::CALIB_CB_ADAPTIVE_THRESH | cv::CALIB_CB_NORMALIZE_IMAGE);
}

}  // namespace

std::vector<cv::Point2f> TargetDetector::Impl::CornerSeeds(const cv::Mat& mat,
                                                           const PinholeCamera& cam,
                                                           const Pose* prior, Detection* d) const {
  const std::size_t nf = target.features.size();
  std::vector<cv::Point2f> pts;
  if (prior != nullptr) {
    d->used_prior = true;
    for (const auto& f : target.features) {
      const Eigen::Vector3d pc = *prior * f.p_TF_T;
      if (!(pc.z() > 0)) {
        pts.clear();
        break;
      }
      const Eigen::Vector2d uv = cam.ToPixel(ProjectNormalized(pc));
      pts.emplace_back(static_cast<float>(uv.x()), static_cast<float>(uv.y()));
    }
  } else if (target.grid_rows > 0 && target.grid_cols > 0 &&
             static_cast<std::size_t>(target.grid_rows * target.grid_cols) == nf) {
    const bool found = FindBoard(mat, cv::Size(target.grid_cols, target.grid_rows), &pts);
    if (!found || pts.size() != nf) pts.clear();
    if (!pts.empty() && !OrderByColour(mat, &pts)) {
      // OpenCV's order is row-major from one end; the board is 180° symmetric: choose the
      // order that puts target +x towards image +u (convention), reversed otherwise.
      const cv::Point2f dx = pts[1] - pts[0];
      const bool reverse = dx.x < 0;
      if (reverse) std::reverse(pts.begin(), pts.end());
      d->by_convention = true;
    }
  }
  return pts;
}

namespace {

// Mean gray level of the (2h + 1)² pixels around q; < 0 if they are not all in the image.
double MeanGrayAround(const cv::Mat& mat, const cv::Point2f& q, int h) {
  const int u = static_cast<int>(std::lround(q.x)), v = static_cast<int>(std::lround(q.y));
  if (u - h < 0 || v - h < 0 || u + h >= mat.cols || v + h >= mat.rows) return -1.0;
  double sum = 0.0;
  for (int j = v - h; j <= v + h; ++j) {
    const std::uint8_t* row = mat.ptr<std::uint8_t>(j);
    for (int i = u - h; i <= u + h; ++i) sum += row[i];
  }
  return sum / ((2 * h + 1) * (2 * h + 1));
}

// The 3 × 3 mean of the source around (x, y) (in the image: callers check).
double Mean3(const cv::Mat& mat, int x, int y) {
  double sum = 0.0;
  for (int j = y - 1; j <= y + 1; ++j) {
    const std::uint8_t* row = mat.ptr<std::uint8_t>(j);
    sum += row[x - 1] + row[x] + row[x + 1];
  }
  return sum / 9.0;
}

// Whether a pixel of the 7 × 7 around (x, y), in the image, is below 128 (a dark square within
// 3 px: the edge's ramp, which is no noise).
bool NearDark(const cv::Mat& mat, int x, int y) {
  for (int j = std::max(0, y - 3); j <= std::min(mat.rows - 1, y + 3); ++j) {
    const std::uint8_t* row = mat.ptr<std::uint8_t>(j);
    for (int i = std::max(0, x - 3); i <= std::min(mat.cols - 1, x + 3); ++i) {
      if (row[i] < 128) return true;
    }
  }
  return false;
}

// Whether no pixel of the 3 × 3 around (x, y) is at 0 or 255 (the clip).
bool Unclipped3(const cv::Mat& mat, int x, int y) {
  for (int j = y - 1; j <= y + 1; ++j) {
    const std::uint8_t* row = mat.ptr<std::uint8_t>(j);
    for (int i = x - 1; i <= x + 1; ++i) {
      if (row[i] == 0 || row[i] == 255) return false;
    }
  }
  return true;
}

// cornerSubPix's patch (side 2 win + 3) at q: its first source pixel (ix, iy) and the
// bilinear fractions (a, b), as cv::getRectSubPix samples it; false near the border.
struct CornerPatch {
  int win = 0, side = 0, ix = 0, iy = 0;
  double a = 0.0, b = 0.0;
};
bool PatchAt(const cv::Mat& mat, const cv::Point2f& q, int win, CornerPatch* p) {
  p->win = win;
  p->side = 2 * win + 3;
  const double x0 = q.x - 0.5 * (p->side - 1), y0 = q.y - 0.5 * (p->side - 1);
  p->ix = static_cast<int>(std::floor(x0));
  p->iy = static_cast<int>(std::floor(y0));
  p->a = x0 - p->ix;
  p->b = y0 - p->iy;
  return p->ix >= 1 && p->iy >= 1 && p->ix + p->side + 1 < mat.cols &&
         p->iy + p->side + 1 < mat.rows;
}

// The gray noise σ before the clip near the corners, from the bright plateau pixels of their
// patches (3 × 3 mean >= 192, no dark pixel within 3 px): where most of them are clear of the clip
// (a tilted board's white is sampled below 255, and not flat), the σ of each pixel's difference to
// its 3 × 3 mean (× 9/8, less the rounding), so a slope is no noise; else CensoredSigma over their
// histogram, as the discs' rim. 0 where too few.
double CornerNoiseSigma(const cv::Mat& mat, const std::vector<cv::Point2f>& pts, int win) {
  std::array<int, 256> hist{};
  int n = 0, n_free = 0;
  double sum2 = 0.0;
  for (const cv::Point2f& q : pts) {
    CornerPatch p;
    if (!PatchAt(mat, q, win, &p)) continue;
    for (int y = p.iy; y <= p.iy + p.side; ++y) {
      for (int x = p.ix; x <= p.ix + p.side; ++x) {
        const double m3 = Mean3(mat, x, y);
        if (m3 < 192.0 || NearDark(mat, x, y)) continue;
        const int v = mat.ptr<std::uint8_t>(y)[x];
        ++hist[v];
        ++n;
        if (Unclipped3(mat, x, y)) {
          sum2 += (v - m3) * (v - m3);
          ++n_free;
        }
      }
    }
  }
  if (n_free >= 32 && n_free * 2 >= n) {
    return std::sqrt(std::max(0.0, sum2 / n_free * 9.0 / 8.0 - 1.0 / 12.0));
  }
  if (n < 32) return 0.0;
  return CensoredSigma(hist, n, std::sqrt(sum2 / std::max(n_free, 1) * 9.0 / 8.0));
}

// Σ_k Var(n_k) S_k S_kᵀ over the source pixels k of patch p, S_k = Σ_m ∂F/∂J_m ∂J_m/∂I_k
// (D the ∂F/∂J of the patch pixels, through the bilinear sampling), Var(n_k) the clipped
// normal's (+ 1/12 rounding) at the pixel's noise-free level.
Eigen::Matrix2d SourceNoise(const cv::Mat& mat, const CornerPatch& p,
                            const std::vector<Eigen::Vector2d>& D, double s) {
  const int n = p.side;
  const int ns = n + 1;
  std::vector<Eigen::Vector2d> S(ns * ns, Eigen::Vector2d::Zero());
  for (int i = 0; i < n; ++i) {
    for (int j = 0; j < n; ++j) {
      const Eigen::Vector2d& d = D[i * n + j];
      S[i * ns + j] += (1 - p.a) * (1 - p.b) * d;
      S[i * ns + j + 1] += p.a * (1 - p.b) * d;
      S[(i + 1) * ns + j] += (1 - p.a) * p.b * d;
      S[(i + 1) * ns + j + 1] += p.a * p.b * d;
    }
  }
  Eigen::Matrix2d B = Eigen::Matrix2d::Zero();
  for (int i = 0; i < ns; ++i) {
    for (int j = 0; j < ns; ++j) {
      const Eigen::Vector2d& d = S[i * ns + j];
      if (d.squaredNorm() == 0.0) continue;
      const double mu = UnclippedLevel(Mean3(mat, p.ix + j, p.iy + i), s);
      const Clamped cl = ClampedNormal(mu, s, 0.0, 255.0);
      B += (cl.var + cl.inside / 12.0) * d * d.transpose();
    }
  }
  return B;
}

// The covariance (px²) of cornerSubPix's corner q, to first order in the gray noise. At
// convergence F = Σ m g gᵀ r = 0 over the window (m OpenCV's Gaussian mask, g the central
// difference of the patch sampled bilinearly at q, r the pixel's offset from q), so
// δq = A⁻¹ Σ_k (∂F/∂I_k) n_k with A = Σ m g gᵀ: the standard σ² A⁻¹ in the sandwich form,
// with the central differences' correlations and the interpolation followed exactly. Each
// source pixel's noise variance is the clipped normal's (+ 1/12 rounding) at its noise-free
// level (its 3 × 3 mean inverted through the clip), s the σ before the clip. Zero if A is
// singular or q is near the border.
Eigen::Matrix2d CornerCovariance(const cv::Mat& mat, const cv::Point2f& q, int win, double s) {
  CornerPatch p;
  if (!PatchAt(mat, q, win, &p) || !(s > 0.0)) return Eigen::Matrix2d::Zero();
  const int n = p.side;
  std::vector<double> J(n * n);
  for (int i = 0; i < n; ++i) {
    const std::uint8_t* r0 = mat.ptr<std::uint8_t>(p.iy + i);
    const std::uint8_t* r1 = mat.ptr<std::uint8_t>(p.iy + i + 1);
    for (int j = 0; j < n; ++j) {
      const int x = p.ix + j;
      J[i * n + j] = (1 - p.a) * (1 - p.b) * r0[x] + p.a * (1 - p.b) * r0[x + 1] +
                     (1 - p.a) * p.b * r1[x] + p.a * p.b * r1[x + 1];
    }
  }
  Eigen::Matrix2d A = Eigen::Matrix2d::Zero();
  std::vector<Eigen::Vector2d> D(n * n, Eigen::Vector2d::Zero());  // ∂F/∂J per patch pixel
  for (int i = 0; i <= 2 * win; ++i) {
    const double yy = static_cast<double>(i - win) / win;
    for (int j = 0; j <= 2 * win; ++j) {
      const double xx = static_cast<double>(j - win) / win;
      const double m = std::exp(-yy * yy) * std::exp(-xx * xx);
      const int c = (i + 1) * n + j + 1;
      const Eigen::Vector2d g(J[c + 1] - J[c - 1], J[c + n] - J[c - n]);
      const Eigen::Vector2d r(j - win, i - win);
      A += m * g * g.transpose();
      const double gr = g.dot(r);
      const Eigen::Vector2d dx = m * (Eigen::Vector2d(gr, 0.0) + g * r.x());
      const Eigen::Vector2d dy = m * (Eigen::Vector2d(0.0, gr) + g * r.y());
      D[c + 1] += dx;
      D[c - 1] -= dx;
      D[c + n] += dy;
      D[c - n] -= dy;
    }
  }
  if (!(A.determinant() > 1e-12 * A.trace() * A.trace())) return Eigen::Matrix2d::Zero();
  const Eigen::Matrix2d Ai = A.inverse();
  const Eigen::Matrix2d cov = Ai * SourceNoise(mat, p, D, s) * Ai.transpose();
  return 0.5 * (cov + cov.transpose());
}

}  // namespace

// A board whose half-turn changes the colours (odd × even squares, first_square known):
// OpenCV's corners, row-major from one end, put in the target's order by the colour of the
// squares beyond the first and the last corner (a mirrored order is first turned the way the
// printed face is seen: target +x, +y as image +u, +v at the fronto-parallel view). False,
// *pts unchanged, where the colours cannot decide: a board the half-turn maps onto itself,
// colours unknown, a corner square out of the image or too little contrast.
bool TargetDetector::Impl::OrderByColour(const cv::Mat& mat, std::vector<cv::Point2f>* pts) const {
  const int n = static_cast<int>(pts->size()), cols = target.grid_cols;
  const int first = target.CornerPolarity(0), last = target.CornerPolarity(n - 1);
  if (first == 0 || first == last || cols < 2 || n < 2 * cols) return false;
  std::vector<cv::Point2f> p = *pts;
  const cv::Point2f x0 = p[1] - p[0], y0 = p[cols] - p[0];
  if (x0.x * y0.y - x0.y * y0.x < 0) {  // mirrored: reverse each row
    for (int r = 0; r < n / cols; ++r)
      std::reverse(p.begin() + r * cols, p.begin() + (r + 1) * cols);
  }
  const cv::Point2f dx0 = p[1] - p[0], dy0 = p[cols] - p[0];
  const cv::Point2f dx1 = p[n - 1] - p[n - 2], dy1 = p[n - 1] - p[n - 1 - cols];
  const double side = std::min({cv::norm(dx0), cv::norm(dy0), cv::norm(dx1), cv::norm(dy1)});
  const int h = std::max(1, static_cast<int>(0.2 * side));
  const double g0 = MeanGrayAround(mat, p[0] - 0.5f * dx0 - 0.5f * dy0, h);
  const double g1 = MeanGrayAround(mat, p[n - 1] + 0.5f * dx1 + 0.5f * dy1, h);
  if (g0 < 0.0 || g1 < 0.0 || std::abs(g0 - g1) < options.min_contrast) return false;
  // Polarity +1: the square beyond the corner on its (−,−) (first) or (+,+) (last) side is dark.
  if ((g0 < g1) != (first > 0)) std::reverse(p.begin(), p.end());
  *pts = std::move(p);
  return true;
}

// Whether tracking from the prior's predictions `seeds` went astray: a corner refined more
// than half its window away from its seed, or lost (the camera moved further than the window
// since the prior).
bool TargetDetector::Impl::TrackedAstray(const std::vector<cv::Point2f>& seeds,
                                         const Detection& d) const {
  if (seeds.size() != target.features.size()) return false;
  const double reach = 0.5 * options.corner_window_px;
  for (const Correspondence& c : d.features) {
    const cv::Point2f& s = seeds[c.feature_index];
    if (std::hypot(c.uv.x() - s.x, c.uv.y() - s.y) > reach) return true;
  }
  return false;
}

// The whole board found again (cv::findChessboardCorners), its corners in whichever of the
// grid's four orders (OpenCV's, reversed, each row reversed, each column reversed) lies
// nearest the predictions: the assignment follows the prior, symmetric boards included.
bool TargetDetector::Impl::FindNearPrediction(const cv::Mat& mat,
                                              const std::vector<cv::Point2f>& predicted,
                                              std::vector<cv::Point2f>* pts) const {
  const int rows = target.grid_rows, cols = target.grid_cols;
  const std::size_t nf = target.features.size();
  if (rows <= 0 || cols <= 0 || static_cast<std::size_t>(rows * cols) != nf) return false;
  std::vector<cv::Point2f> found;
  if (!FindBoard(mat, cv::Size(cols, rows), &found) || found.size() != nf) {
    return false;
  }
  double best = std::numeric_limits<double>::infinity();
  for (int flip = 0; flip < 4; ++flip) {
    std::vector<cv::Point2f> order(nf);
    double ss = 0.0;
    for (int r = 0; r < rows; ++r) {
      for (int c = 0; c < cols; ++c) {
        const int rr = flip & 1 ? rows - 1 - r : r, cc = flip & 2 ? cols - 1 - c : c;
        const cv::Point2f p = found[rr * cols + cc], q = predicted[r * cols + c];
        order[r * cols + c] = p;
        ss += (p.x - q.x) * (p.x - q.x) + (p.y - q.y) * (p.y - q.y);
      }
    }
    if (ss < best) {
      best = ss;
      *pts = std::move(order);
    }
  }
  return true;
}

// cornerSubPix on the seeds clear of the border; a corner that moves more than its window
// (or lies near the border) is missing.
void TargetDetector::Impl::RefineCorners(const cv::Mat& mat, const std::vector<cv::Point2f>& pts,
                                         Detection* d) const {
  const int margin = options.corner_window_px + 2;
  std::vector<cv::Point2f> in;
  std::vector<int> idx;
  for (std::size_t i = 0; i < pts.size(); ++i) {
    if (pts[i].x >= margin && pts[i].y >= margin && pts[i].x < mat.cols - margin &&
        pts[i].y < mat.rows - margin) {
      in.push_back(pts[i]);
      idx.push_back(static_cast<int>(i));
    } else {
      d->missing.push_back(static_cast<int>(i));
    }
  }
  if (in.empty()) return;
  const std::vector<cv::Point2f> before = in;
  cv::cornerSubPix(mat, in, cv::Size(options.corner_window_px, options.corner_window_px),
                   cv::Size(-1, -1),
                   cv::TermCriteria(cv::TermCriteria::EPS + cv::TermCriteria::COUNT, 30, 1e-4));
  const double s = CornerNoiseSigma(mat, in, options.corner_window_px);
  const Eigen::Matrix2d floor =
      options.sigma_floor_px * options.sigma_floor_px * Eigen::Matrix2d::Identity();
  for (std::size_t k = 0; k < in.size(); ++k) {
    const double moved = std::hypot(in[k].x - before[k].x, in[k].y - before[k].y);
    if (moved > options.corner_window_px) {
      d->missing.push_back(idx[k]);
      continue;
    }
    Correspondence c;
    c.p_T = target.features[idx[k]].p_TF_T;
    c.uv = Eigen::Vector2d(in[k].x, in[k].y);
    const Eigen::Matrix2d cov = CornerCovariance(mat, in[k], options.corner_window_px, s);
    if (cov.trace() > 0.0 && cov.determinant() > 0.0) {
      c.cov_px = cov + floor;
      c.sigma_px = std::sqrt(0.5 * c.cov_px.trace());
    } else {
      c.sigma_px = std::max(options.sigma_floor_px, 0.05);  // no model: the old fixed σ
    }
    c.feature_index = idx[k];
    d->features.push_back(c);
  }
}

Detection TargetDetector::Impl::DetectCorners(const Image8& im, const std::uint8_t* g,
                                              const PinholeCamera& cam, const Pose* prior) {
  Detection d;
  const cv::Mat mat(im.height, im.width, CV_8UC1, const_cast<std::uint8_t*>(g));
  const std::vector<cv::Point2f> pts = CornerSeeds(mat, cam, prior, &d);
  if (pts.size() == target.features.size()) RefineCorners(mat, pts, &d);
  if (prior != nullptr && TrackedAstray(pts, d)) {
    std::vector<cv::Point2f> found;
    if (FindNearPrediction(mat, pts, &found)) {
      d = Detection();
      d.used_prior = true;
      RefineCorners(mat, found, &d);
    }
  }
  std::sort(d.missing.begin(), d.missing.end());
  d.partial = !d.missing.empty();
  d.status = d.features.size() >= 4 ? Status::kOk
             : d.features.empty()   ? Status::kLost
                                    : Status::kTooFewFeatures;
  if (d.features.empty()) d.message = "checkerboard not found";
  return d;
}

Detection TargetDetector::Detect(const Image8& image, const PinholeCamera& camera,
                                 const Pose* prior) {
  Impl& m = *impl_;
  Detection d;
  if (!m.options_problem.empty()) {
    d.status = Status::kFailed;
    d.message = "invalid detector options: " + m.options_problem;
    return d;
  }
  if (image.width != camera.width || image.height != camera.height || image.width <= 0 ||
      (image.channels != 1 && image.channels != 3) ||
      image.data.size() < static_cast<std::size_t>(image.width) * image.height * image.channels) {
    d.status = Status::kFailed;
    d.message = "image size/channels do not match the camera";
    return d;
  }
  if (prior != nullptr && !(prior->translation().z() > 0.0)) prior = nullptr;
  const int w = image.width, h = image.height;
  const std::uint8_t* g = m.Gray(image);
  if (m.corners) return m.DetectCorners(image, g, camera, prior);
  g = m.Denoise(g, w, h);
  m.blobs.clear();
  if (prior != nullptr) {
    m.TrackBlobs(g, w, h, camera, *prior);
    d = m.AssignDiscs(m.blobs, camera, prior);
    if (d.missing.empty()) return d;
    m.blobs.clear();  // fall back to the whole frame, still assigned with the prior
  }
  m.Scan(g, w, h, Rect{0, 0, w, h}, &m.blobs);
  d = m.AssignDiscs(m.blobs, camera, prior);
  return d;
}

// Tracking: refine directly at each predicted disc (one threshold for the frame, from the
// samples of the predicted target's bounding box), into blobs.
void TargetDetector::Impl::TrackBlobs(const std::uint8_t* g, int w, int h, const PinholeCamera& cam,
                                      const Pose& prior) {
  Rect bb{w, h, 0, 0};
  const std::vector<PredictedDisc> preds = PredictDiscs(cam, prior, &bb);
  bb = Rect{std::max(0, bb.x0), std::max(0, bb.y0), std::min(w, bb.x1), std::min(h, bb.y1)};
  const int thr = TrackingThreshold(g, w, bb);
  if (thr < 0) return;
  for (const PredictedDisc& p : preds) {
    Blob b;
    if (!RefineAtPrediction(g, w, h, thr, p, &b)) continue;
    bool dup = false;
    for (const Blob& o : blobs) dup = dup || (o.centre - b.centre).norm() < 1.0;
    if (!dup) blobs.push_back(b);
  }
}

// Every feature and marker in front of the camera at the prior, in target order; *bb grows
// to their bounding box.
std::vector<PredictedDisc> TargetDetector::Impl::PredictDiscs(const PinholeCamera& cam,
                                                              const Pose& prior, Rect* bb) const {
  std::vector<PredictedDisc> preds;
  const auto predict = [&](const TargetFeature& f) {
    const Eigen::Vector3d pc = prior * f.p_TF_T;
    if (!(pc.z() > 0.0)) return;
    const Eigen::Vector2d uv = cam.ToPixel(ProjectNormalized(pc));
    const double r = f.radius_m * std::max(cam.fx, cam.fy) / pc.z();
    if (!uv.allFinite() || !std::isfinite(r)) return;
    preds.push_back({uv, r});
    bb->x0 = std::min(bb->x0, static_cast<int>(uv.x() - r));
    bb->y0 = std::min(bb->y0, static_cast<int>(uv.y() - r));
    bb->x1 = std::max(bb->x1, static_cast<int>(uv.x() + r) + 1);
    bb->y1 = std::max(bb->y1, static_cast<int>(uv.y() + r) + 1);
  };
  for (const auto& f : target.features) predict(f);
  for (const auto& f : target.markers) predict(f);
  return preds;
}

// The fixed threshold, or Otsu's on the coarse samples of bb (-1 where bb is too small).
int TargetDetector::Impl::TrackingThreshold(const std::uint8_t* g, int w, const Rect& bb) const {
  int thr = options.threshold;
  if (thr < 0 && bb.x1 > bb.x0 + 4 && bb.y1 > bb.y0 + 4) {
    int hist[256] = {0}, total = 0;
    const int s = std::max(2, options.seed_stride);
    for (int y = bb.y0; y < bb.y1; y += s) {
      for (int x = bb.x0; x < bb.x1; x += s) {
        ++hist[g[y * w + x]];
        ++total;
      }
    }
    thr = Otsu(hist, total) + 1;
  }
  return thr;
}

bool TargetDetector::Impl::RefineAtPrediction(const std::uint8_t* g, int w, int h, int thr,
                                              const PredictedDisc& p, Blob* b) const {
  const double half = 1.3 * p.r + options.track_margin_px;
  const Rect box{static_cast<int>(p.uv.x() - half), static_cast<int>(p.uv.y() - half),
                 static_cast<int>(p.uv.x() + half) + 1, static_cast<int>(p.uv.y() + half) + 1};
  if (Refine(g, w, h, thr, box, b)) return true;
  // The margin may reach past the plate's edge: retry tight around the prediction.
  const double tight = 1.1 * p.r + 3.0;
  const Rect tbox{static_cast<int>(p.uv.x() - tight), static_cast<int>(p.uv.y() - tight),
                  static_cast<int>(p.uv.x() + tight) + 1, static_cast<int>(p.uv.y() + tight) + 1};
  return Refine(g, w, h, thr, tbox, b);
}

}  // namespace pulsevs::vision
