#include "core/target.h"

#include <algorithm>
#include <cmath>
#include <tuple>

namespace pulsevs {
namespace {

// A mark as the symmetry search compares it: position on the plate, kind, radius, polarity.
struct Mark {
  Eigen::Vector2d p;
  FeatureKind kind;
  double radius;
  int polarity;
};

// (x, y) turned by k quarter-turns about +z, exactly (negations and swaps only).
Eigen::Vector2d QuarterTurns(const Eigen::Vector2d& p, int k) {
  switch (k & 3) {
    case 1:
      return {-p.y(), p.x()};
    case 2:
      return {-p.x(), -p.y()};
    case 3:
      return {p.y(), -p.x()};
    default:
      return p;
  }
}

// The marks sorted by cells of side tol: a mark within tol of a point lies in one of the
// 3 × 3 cells around the point's.
class MarkIndex {
 public:
  MarkIndex(const std::vector<Mark>& marks, double tol) : marks_(marks), tol_(tol) {
    for (std::size_t i = 0; i < marks.size(); ++i) {
      const auto [cx, cy] = Cell(marks[i].p);
      cells_.emplace_back(cx, cy, static_cast<int>(i));
    }
    std::sort(cells_.begin(), cells_.end());
  }
  // An unused mark like q (kind, radius, polarity) within tol of it, marked used; -1 if none.
  int Take(const Mark& q, std::vector<char>* used) const {
    const auto [cx, cy] = Cell(q.p);
    for (long long dx = -1; dx <= 1; ++dx) {
      for (long long dy = -1; dy <= 1; ++dy) {
        auto it =
            std::lower_bound(cells_.begin(), cells_.end(), std::make_tuple(cx + dx, cy + dy, -1));
        for (; it != cells_.end() && std::get<0>(*it) == cx + dx && std::get<1>(*it) == cy + dy;
             ++it) {
          const int j = std::get<2>(*it);
          const Mark& m = marks_[j];
          if ((*used)[j] || m.kind != q.kind || m.polarity != q.polarity ||
              std::abs(m.radius - q.radius) > tol_ || (m.p - q.p).norm() > tol_) {
            continue;
          }
          (*used)[j] = 1;
          return j;
        }
      }
    }
    return -1;
  }

 private:
  std::pair<long long, long long> Cell(const Eigen::Vector2d& p) const {
    const auto c = [&](double v) {
      return static_cast<long long>(std::floor(std::clamp(v / tol_, -4e18, 4e18)));
    };
    return {c(p.x()), c(p.y())};
  }
  const std::vector<Mark>& marks_;
  double tol_;
  std::vector<std::tuple<long long, long long, int>> cells_;
};

// The permutation that k quarter-turns induce on `marks` (mark i goes to mark map[i]), or
// empty if they do not map the marks onto themselves.
std::vector<int> MapUnder(const std::vector<Mark>& marks, int k, double tol) {
  const MarkIndex index(marks, tol);
  std::vector<char> used(marks.size(), 0);
  std::vector<int> map(marks.size(), -1);
  for (std::size_t i = 0; i < marks.size(); ++i) {
    Mark q = marks[i];
    q.p = QuarterTurns(q.p, k);
    if (k % 2 != 0) q.polarity = -q.polarity;  // a quarter-turn swaps the dark diagonal
    map[i] = index.Take(q, &used);
    if (map[i] < 0) return {};
  }
  return map;
}

std::vector<Mark> Marks(const PlanarTarget& t, const std::vector<TargetFeature>& list,
                        bool features) {
  std::vector<Mark> out;
  out.reserve(list.size());
  for (std::size_t i = 0; i < list.size(); ++i) {
    const TargetFeature& f = list[i];
    out.push_back({f.p_TF_T.head<2>(), f.kind, f.kind == FeatureKind::kDisc ? f.radius_m : 0.0,
                   features ? t.CornerPolarity(static_cast<int>(i)) : 0});
  }
  return out;
}

}  // namespace

std::vector<Eigen::Vector3d> PlanarTarget::Points() const {
  std::vector<Eigen::Vector3d> out;
  out.reserve(features.size());
  for (const auto& f : features) out.push_back(f.p_TF_T);
  return out;
}

int PlanarTarget::CornerPolarity(int i) const {
  if (first_square == 0 || grid_cols <= 0 || i < 0 || i >= static_cast<int>(features.size()) ||
      features[i].kind != FeatureKind::kCorner) {
    return 0;
  }
  return (i / grid_cols + i % grid_cols) % 2 == 0 ? first_square : -first_square;
}

std::vector<Pose> PlanarTarget::SymmetryPoses() const {
  std::vector<Pose> out;
  for (const TargetSymmetry& s : symmetries) out.push_back(s.X_TTs);
  return out;
}

std::vector<TargetSymmetry> FindSymmetries(const PlanarTarget& t, double tol_m) {
  std::vector<TargetSymmetry> out;
  if (t.features.empty() || !(tol_m > 0.0)) return out;
  const std::vector<Mark> features = Marks(t, t.features, true),
                          markers = Marks(t, t.markers, false);
  for (int k = 1; k <= 3; ++k) {
    if (k % 2 != 0 && !(std::abs(t.plate_width_m - t.plate_height_m) <= tol_m)) continue;
    TargetSymmetry s;
    s.angle_deg = 90 * k;
    s.feature_map = MapUnder(features, k, tol_m);
    if (s.feature_map.empty()) continue;
    s.marker_map = MapUnder(markers, k, tol_m);
    if (s.marker_map.empty() && !markers.empty()) continue;
    Eigen::Matrix3d R = Eigen::Matrix3d::Identity();
    R.topLeftCorner<2, 2>().col(0) = QuarterTurns(Eigen::Vector2d(1, 0), k);
    R.topLeftCorner<2, 2>().col(1) = QuarterTurns(Eigen::Vector2d(0, 1), k);
    s.X_TTs = Pose::FromTrustedRotation(R, Eigen::Vector3d::Zero());
    out.push_back(std::move(s));
  }
  return out;
}

PlanarTarget PlanarTarget::PaperSquare(double side_m) {
  PlanarTarget t;
  t.name = "paper-square";
  const double h = 0.5 * side_m;
  const double xy[4][2] = {{-h, -h}, {h, -h}, {h, h}, {-h, h}};
  for (const auto& c : xy) {
    t.features.push_back({Eigen::Vector3d(c[0], c[1], 0.0), FeatureKind::kDisc, 0.0});
  }
  t.plate_width_m = t.plate_height_m = 2.0 * side_m;
  return t;
}

std::string MeshSizeProblem(std::string_view text, const std::string& path) {
  long v = 0, vt = 0, vn = 0, tris = 0, line = 0;
  for (std::size_t at = 0; at < text.size();) {
    std::size_t end = text.find('\n', at);
    if (end == std::string_view::npos) end = text.size();
    const std::string_view l = text.substr(at, end - at);
    at = end + 1;
    ++line;
    v += l.starts_with("v ") || l.starts_with("v\t");
    vt += l.starts_with("vt");
    vn += l.starts_with("vn");
    if (l.starts_with("f ") || l.starts_with("f\t")) {
      long corners = 0;  // the blank-separated items after "f"
      for (std::size_t i = 1; i < l.size(); ++i) {
        const bool blank = l[i] == ' ' || l[i] == '\t' || l[i] == '\r';
        corners += !blank && (l[i - 1] == ' ' || l[i - 1] == '\t');
      }
      tris += corners > 2 ? corners - 2 : 0;
    }
    if (std::max({v, vt, vn}) > kMaxMeshVertices || tris > kMaxMeshTriangles) {
      return path + ":" + std::to_string(line) + ": more than " + std::to_string(kMaxMeshVertices) +
             " vertices or " + std::to_string(kMaxMeshTriangles) +
             " triangles; expected a target mesh (a plate has 2 triangles)";
    }
  }
  return "";
}

}  // namespace pulsevs
