#pragma once
// Planar feature targets.
//
// Target frame T (the paper's O): the features lie in the plane z = 0, centred on the
// origin; the printed face is seen from the −z side, so X_CT = (I, (0, 0, D)) is the
// fronto-parallel view at distance D. In the target frame +x is "right" and +y "down" on
// the printed face as the camera sees it at that pose.
#include <Eigen/Core>
#include <string>
#include <string_view>
#include <vector>

#include "core/pose.h"

namespace pulsevs {

enum class FeatureKind { kDisc, kCorner };

struct TargetFeature {
  Eigen::Vector3d p_TF_T = Eigen::Vector3d::Zero();  // feature point in T (z = 0), m
  FeatureKind kind = FeatureKind::kDisc;
  double radius_m = 0.0;  // discs only
};

// A rotation of the plate about its normal (z in T, through T's origin) by a quarter-turn
// multiple that maps the plate, its features and its markers onto themselves: a camera at
// X_CT and one at X_CT · X_TTs⁻¹ see the same image.
struct TargetSymmetry {
  int angle_deg = 180;  // 90, 180 or 270, about +z of T
  Pose X_TTs;           // the rotated plate frame T' in T (rotation only)
  // The features (markers) it permutes: features[feature_map[i]] lies at X_TTs · features[i].
  std::vector<int> feature_map, marker_map;
};

struct PlanarTarget {
  std::string name;
  // The features whose points are used for pose estimation and control, in a fixed order.
  std::vector<TargetFeature> features;
  // Marks that are not pose features but make the assignment unambiguous (e.g. an
  // orientation dot); may be empty.
  std::vector<TargetFeature> markers;
  // Grid layout for circle grids and checkerboards (rows × cols of features), 0 otherwise.
  int grid_rows = 0, grid_cols = 0;
  // Plate extent in T, metres (the plate is centred on the origin).
  double plate_width_m = 0.0, plate_height_m = 0.0;
  // Checkerboards (a grid of corners, row-major from (−,−)): +1 when the square diagonally
  // beyond features[0] on its (−,−) side is dark, −1 when it is light, 0 unknown (then the
  // colours enter neither the symmetry nor the detection).
  int first_square = 0;
  // The plate's rotational symmetries, identity excluded (FindSymmetries; filled when a
  // target asset is loaded, empty for a target built in code).
  std::vector<TargetSymmetry> symmetries;

  std::vector<Eigen::Vector3d> Points() const;
  // Corner i of a checkerboard: +1 when the squares at its (−,−) and (+,+) sides are dark,
  // −1 when those at (+,−) and (−,+) are, 0 unknown (first_square 0, or not a corner grid).
  int CornerPolarity(int i) const;
  // The X_TTs of `symmetries`, in order.
  std::vector<Pose> SymmetryPoses() const;

  // The paper scenario's target: 4 points at the corners of a square of side `side_m`,
  // ordered (−,−), (+,−), (+,+), (−,+) in (x, y).
  static PlanarTarget PaperSquare(double side_m = 0.1);
};

// Every quarter-turn multiple (90, 180, 270 degrees) about the plate's normal that maps the
// plate (90/270 only for a square plate), every feature onto a feature of the same kind and
// radius (corners: the same polarity, turned) and every marker onto a marker, each point to
// within tol_m. O(n log n) in the number of marks.
std::vector<TargetSymmetry> FindSymmetries(const PlanarTarget& t, double tol_m = 1e-6);

// The most a target mesh (Wavefront OBJ) may hold, counted in its text before any parser
// builds it (assimp's scene costs a few hundred bytes a vertex; a target plate has 2
// triangles): v, vt and vn lines, each kind, and triangles after triangulation (n − 2 a face
// of n corners).
inline constexpr long kMaxMeshVertices = 200000;
inline constexpr long kMaxMeshTriangles = 200000;

// "" or, past a bound, "PATH:LINE: more than ..." (the line where it was passed).
std::string MeshSizeProblem(std::string_view obj_text, const std::string& path);

}  // namespace pulsevs
