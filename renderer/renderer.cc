#include "renderer/renderer.h"

#include <EGL/egl.h>
#include <EGL/eglext.h>
#include <GLES3/gl32.h>
#include <dlfcn.h>
#include <link.h>

#include <Eigen/LU>
#include <algorithm>
#include <cmath>
#include <cstring>
#include <map>
#include <mutex>
#include <random>
#include <sstream>
#include <utility>
#include <vector>

#include "core/error.h"
#include "core/lens.h"
#include "renderer/image_formation_internal.h"
#include "renderer/projection.h"
#include "renderer/sensor_pass_internal.h"
#include "renderer/target_data_internal.h"

namespace pulsevs::renderer {
namespace {

const char* EglErrorName(EGLint e) {
  switch (e) {
    case EGL_SUCCESS:
      return "EGL_SUCCESS";
    case EGL_NOT_INITIALIZED:
      return "EGL_NOT_INITIALIZED";
    case EGL_BAD_ACCESS:
      return "EGL_BAD_ACCESS";
    case EGL_BAD_ALLOC:
      return "EGL_BAD_ALLOC";
    case EGL_BAD_ATTRIBUTE:
      return "EGL_BAD_ATTRIBUTE";
    case EGL_BAD_CONFIG:
      return "EGL_BAD_CONFIG";
    case EGL_BAD_CONTEXT:
      return "EGL_BAD_CONTEXT";
    case EGL_BAD_DISPLAY:
      return "EGL_BAD_DISPLAY";
    case EGL_BAD_MATCH:
      return "EGL_BAD_MATCH";
    case EGL_BAD_PARAMETER:
      return "EGL_BAD_PARAMETER";
    case EGL_BAD_SURFACE:
      return "EGL_BAD_SURFACE";
    default:
      return "EGL error";
  }
}

std::string EglFailure(const std::string& call) {
  const EGLint e = eglGetError();
  std::ostringstream os;
  os << call << " failed (" << EglErrorName(e) << " 0x" << std::hex << e << ")";
  return os.str();
}

bool HasExtension(const char* list, const char* name) {
  if (list == nullptr) return false;
  const size_t n = std::strlen(name);
  for (const char* p = list; (p = std::strstr(p, name)) != nullptr; p += n) {
    if ((p == list || p[-1] == ' ') && (p[n] == ' ' || p[n] == '\0')) return true;
  }
  return false;
}

// A display that has served a renderer stays initialised when its renderers are gone (a
// later Renderer then skips driver start-up) until ReleaseIdleDisplays: eglTerminate is
// process-wide (it would pull the display from under other renderers), so only a display
// with no live renderer is terminated.
std::mutex g_display_mutex;
// Held from a display's eglInitialize to its MarkDisplayUsed (CreateContext), and by
// HoldDisplayStarts: taken before g_display_mutex.
std::mutex g_display_start_mutex;
std::map<EGLDisplay, int> g_display_users;  // the initialised displays: live renderers on each
std::vector<std::function<void()>> g_idle_releases;  // RegisterIdleRelease's

void MarkDisplayUsed(EGLDisplay d) {
  std::lock_guard<std::mutex> lock(g_display_mutex);
  ++g_display_users[d];
}
void MarkDisplayUnused(EGLDisplay d) {
  std::lock_guard<std::mutex> lock(g_display_mutex);
  --g_display_users[d];
}
// For a display that failed half-way and is used by nobody else.
void TerminateIfUnused(EGLDisplay d) {
  std::lock_guard<std::mutex> lock(g_display_mutex);
  if (g_display_users.find(d) == g_display_users.end()) eglTerminate(d);
}

const char* kSceneVs = R"(#version 300 es
layout(location = 0) in vec3 a_pos;
layout(location = 1) in vec2 a_uv;
uniform mat4 u_mvp;
out vec2 v_uv;
void main() {
  v_uv = a_uv;
  gl_Position = u_mvp * vec4(a_pos, 1.0);
}
)";

const char* kSceneFs = R"(#version 300 es
precision highp float;
uniform sampler2D u_tex;
uniform float u_lod_bias;
in vec2 v_uv;
out vec4 o_color;
void main() {
  float g = texture(u_tex, v_uv, u_lod_bias).r;
  o_color = vec4(g, g, g, 1.0);
}
)";

// The plate of a DiscPrint: one gray.
const char* kFlatFs = R"(#version 300 es
precision highp float;
uniform float u_gray;
out vec4 o_color;
void main() { o_color = vec4(u_gray, u_gray, u_gray, 1.0); }
)";

// The covered fraction of a unit pixel square by a straight edge at signed distance s (px)
// whose unit normal has components (a, b) = (max, min) of |nᵢ| (kDiscFs below).
#define PULSEVS_EDGE_COVERAGE                            \
  "float EdgeCoverage(float s, float a, float b) {\n"    \
  "  float h = 0.5 * (a + b);\n"                         \
  "  if (s >= h) return 1.0;\n"                          \
  "  if (s <= -h) return 0.0;\n"                         \
  "  if (abs(s) <= 0.5 * (a - b)) return 0.5 + s / a;\n" \
  "  float t = h - abs(s);\n"                            \
  "  float tri = t * t / (2.0 * a * b);\n"               \
  "  return s > 0.0 ? 1.0 - tri : tri;\n"                \
  "}\n"

// DiscPrint discs: one quad per disc (its square, grown by the pixel footprint), each
// vertex carrying its disc.
const char* kDiscVs = R"(#version 300 es
layout(location = 0) in vec2 a_xy;
layout(location = 1) in vec3 a_disc;
uniform mat4 u_mvp;
flat out vec3 v_disc;
void main() {
  v_disc = a_disc;
  gl_Position = u_mvp * vec4(a_xy, 0.0, 1.0);
}
)";

// Ink coverage c of the pixel, written as (paper − ink)/255 · c and subtracted from the
// plate by the blend (discs do not overlap, so the subtractions add up exactly).
// The pixel centre (u, v) = gl_FragCoord − 0.5 (OpenCV's convention) maps to the plate
// point q = dehom(H⁻¹ (u, v, 1)); ρ = |q − centre|; ∇ρ (m per px) from ∂q/∂u, ∂q/∂v of
// the homography. The edge is straight across the pixel at signed distance
// s = (r − ρ)/|∇ρ| px with unit normal n = ∇ρ/|∇ρ|; with a = max|nᵢ|, b = min|nᵢ| the
// covered area of the unit square is 0.5 + s/a in the middle band |s| ≤ (a − b)/2 and a
// corner triangle t²/(2ab), t = (a + b)/2 − |s|, beyond it; s is corrected for the edge's
// curvature to first order.
const char* kDiscFs = R"(#version 300 es
precision highp float;
uniform mat3 u_hinv;
uniform vec2 u_half;
uniform float u_depth;
flat in vec3 v_disc;
out vec4 o_color;
)" PULSEVS_EDGE_COVERAGE R"(void main() {
  vec3 h = u_hinv * vec3(gl_FragCoord.xy - 0.5, 1.0);
  vec2 q = h.xy / h.z;
  if (any(greaterThan(abs(q), u_half))) discard;
  vec2 qu = (u_hinv[0].xy - q * u_hinv[0].z) / h.z;
  vec2 qv = (u_hinv[1].xy - q * u_hinv[1].z) / h.z;
  vec2 d = q - v_disc.xy;
  float rho = length(d);
  vec2 n = rho > 0.0 ? d / rho : vec2(1.0, 0.0);
  vec2 g = vec2(dot(n, qu), dot(n, qv));
  float len = length(g);
  vec2 ab = abs(g) / len;
  // Curvature: over the pixel the circle bends away from its tangent by (t·x)²/(2R) at
  // offset x (R = ρ/|∇ρ| px), 1/(24R) on average over the unit square, which the tangent
  // line would count as ink.
  float s = (v_disc.z - rho) / len - len / (24.0 * max(rho, 1e-12));
  float c = EdgeCoverage(s, max(ab.x, ab.y), min(ab.x, ab.y));
  o_color = vec4(u_depth * c, 0.0, 0.0, 1.0);
}
)";

// ---- The timed and lens path (RenderExposure): knots of the motion, a lens, row times. ----
// Shared declarations: the row timing, the knots and the lens. Times are fractions of the
// window's span T from its start t₀: row v starts at v·u_row_t and lasts u_span_t; knot k,
// the camera at t₀ + KnotT(k)·T, k = 0..K (u_segments = K; 0: one instant). Warp(t) is t in
// knot units: k plus the fraction of piece k, the index the knot arrays are read at. Knot
// k's map (plate -> normalized image in the plate's program, its inverse in the discs') is
// u_knots[3k .. 3k + 2] (columns), its time the first column's w.
#define PULSEVS_TIMED_COMMON                                                                       \
  "const int kMaxKnots = 65;\n"                                                                    \
  "uniform int u_segments;\n"                                                                      \
  "uniform float u_row_t;\n"                                                                       \
  "uniform float u_span_t;\n"                                                                      \
  "uniform vec4 u_knots[3 * kMaxKnots];\n"                                                         \
  "float KnotT(int k) { return u_knots[3 * k].w; }\n"                                              \
  "mat3 KnotMap(int k) {\n"                                                                        \
  "  return mat3(u_knots[3 * k].xyz, u_knots[3 * k + 1].xyz, u_knots[3 * k + 2].xyz);\n"           \
  "}\n"                                                                                            \
  "float Warp(float t) {\n"                                                                        \
  "  if (t <= 0.0) return 0.0;\n"                                                                  \
  "  if (t >= 1.0) return float(u_segments);\n"                                                    \
  "  int lo = 0, hi = max(u_segments - 1, 0);\n"                                                   \
  "  while (lo < hi) {\n"                                                                          \
  "    int mid = (lo + hi + 1) >> 1;\n"                                                            \
  "    if (KnotT(mid) <= t) lo = mid; else hi = mid - 1;\n"                                        \
  "  }\n"                                                                                          \
  "  float d = KnotT(lo + 1) - KnotT(lo);\n"                                                       \
  "  return float(lo) + (d > 0.0 ? clamp((t - KnotT(lo)) / d, 0.0, 1.0) : 0.0);\n"                 \
  "}\n"                                                                                            \
  "uniform vec4 u_intr;\n"                                                                         \
  "uniform int u_model;\n"                                                                         \
  "uniform float u_dist[5];\n"                                                                     \
  "vec2 Distort(vec2 x, out mat2 D) {\n"                                                           \
  "  if (u_model == 1) {\n"                                                                        \
  "    float k1 = u_dist[0], k2 = u_dist[1], p1 = u_dist[2], p2 = u_dist[3], k3 = u_dist[4];\n"    \
  "    float r2 = dot(x, x);\n"                                                                    \
  "    float radial = 1.0 + r2 * (k1 + r2 * (k2 + r2 * k3));\n"                                    \
  "    float dr = k1 + r2 * (2.0 * k2 + 3.0 * r2 * k3);\n"                                         \
  "    float xy = x.x * x.y;\n"                                                                    \
  "    vec2 xd = x * radial + vec2(2.0 * p1 * xy + p2 * (r2 + 2.0 * x.x * x.x),\n"                 \
  "                                p1 * (r2 + 2.0 * x.y * x.y) + 2.0 * p2 * xy);\n"                \
  "    float off = 2.0 * xy * dr + 2.0 * p1 * x.x + 2.0 * p2 * x.y;\n"                             \
  "    D = mat2(radial + 2.0 * x.x * x.x * dr + 2.0 * p1 * x.y + 6.0 * p2 * x.x, off,\n"           \
  "             off, radial + 2.0 * x.y * x.y * dr + 6.0 * p1 * x.y + 2.0 * p2 * x.x);\n"          \
  "    return xd;\n"                                                                               \
  "  }\n"                                                                                          \
  "  if (u_model == 2) {\n"                                                                        \
  "    float r = length(x);\n"                                                                     \
  "    if (r < 1e-8) { D = mat2(1.0); return x; }\n"                                               \
  "    float th = atan(r), t2 = th * th;\n"                                                        \
  "    float poly = 1.0 + t2 * (u_dist[0] + t2 * (u_dist[1] + t2 * (u_dist[2] + t2 * "             \
  "u_dist[3])));\n"                                                                                \
  "    float dpoly = 1.0 + t2 * (3.0 * u_dist[0] + t2 * (5.0 * u_dist[1] + t2 * (7.0 * u_dist[2] " \
  "+ t2 * 9.0 * u_dist[3])));\n"                                                                   \
  "    float f = th * poly / r;\n"                                                                 \
  "    float df = (dpoly / (1.0 + r * r) - f) / r;\n"                                              \
  "    D = mat2(f) + (df / r) * outerProduct(x, x);\n"                                             \
  "    return f * x;\n"                                                                            \
  "  }\n"                                                                                          \
  "  D = mat2(1.0);\n"                                                                             \
  "  return x;\n"                                                                                  \
  "}\n"

// Plate of a DiscPrint through the lens, drawn at each vertex's own mid-exposure time (its
// row's): a fine grid of the plate, each vertex projected by the knots' plate -> normalized
// maps interpolated in time, then distorted.
const char* kTimedPlateVs =
    "#version 300 es\n"
    "precision highp float;\n"
    "precision highp int;\n" PULSEVS_TIMED_COMMON
    "layout(location = 0) in vec2 a_xy;\n"
    "uniform vec2 u_size;\n"
    "vec3 At(float t) {\n"
    "  int k = clamp(int(floor(t)), 0, max(u_segments - 1, 0));\n"
    "  int k1 = min(k + 1, u_segments);\n"
    "  float f = clamp(t - float(k), 0.0, 1.0);\n"
    "  return mix(KnotMap(k) * vec3(a_xy, 1.0), KnotMap(k1) * vec3(a_xy, 1.0), f);\n"
    "}\n"
    "vec2 Pixel(vec3 h) {\n"
    "  mat2 D;\n"
    "  return Distort(h.xy / h.z, D) * u_intr.xy + u_intr.zw;\n"
    "}\n"
    "void main() {\n"
    "  vec3 h = At(Warp(0.5));\n"
    "  for (int i = 0; i < 2; ++i) h = At(Warp(Pixel(h).y * u_row_t + 0.5 * u_span_t));\n"
    "  if (h.z <= 0.0) { gl_Position = vec4(0.0, 0.0, 2.0, 1.0); return; }\n"
    "  gl_Position = vec4(2.0 * (Pixel(h) + 0.5) / u_size - 1.0, 0.0, 1.0);\n"
    "}\n";

// Disc quads in pixels (their swept, distorted bounding boxes), each vertex with its disc.
const char* kTimedDiscVs = R"(#version 300 es
layout(location = 0) in vec2 a_px;
layout(location = 1) in vec3 a_disc;
uniform vec2 u_size;
flat out vec3 v_disc;
void main() {
  v_disc = a_disc;
  gl_Position = vec4(2.0 * (a_px + 0.5) / u_size - 1.0, 0.0, 1.0);
}
)";

// The ink of one disc, integrated over the pixel's row window. The pixel centre is
// undistorted by Newton's method (to round-off in float) into the normalized point x, with
// J = ∂x/∂(u, v); at knot k the plate point is q_k = dehom(H_k⁻¹ (x, 1)) with gradient
// G_k = ∂q/∂(u, v). Within a piece q and G move linearly in time; the edge's signed distance
// s (static print's model: (r − ρ)/|∇ρ| less the curvature term) is taken linear between the
// piece's ends, and the coverage c(s) integrated exactly: mean c = (F(s₁) − F(s₀))/(s₁ − s₀)
// with F the antiderivative of the edge coverage.
const char* kTimedDiscFs =
    "#version 300 es\n"
    "precision highp float;\n"
    "precision highp int;\n" PULSEVS_TIMED_COMMON
    R"(uniform vec2 u_half;
uniform float u_depth;
uniform float u_piece_px;  // the most any feature moved (px) between two knots
flat in vec3 v_disc;
out vec4 o_color;

bool Undistort(vec2 uv, out vec2 x, out mat2 J) {
  vec2 xd = (uv - u_intr.zw) / u_intr.xy;
  mat2 K = mat2(1.0 / u_intr.x, 0.0, 0.0, 1.0 / u_intr.y);
  x = xd;
  J = K;
  if (u_model == 0) return true;
  mat2 D;
  if (u_model == 2) {
    // Equidistant: θ_d(θ) = |x_d| solved for θ in [0, π/2), then r = tan θ.
    float rd = length(xd);
    if (rd < 1e-8) return true;
    float th = rd;
    for (int i = 0; i < 30; ++i) {
      float t2 = th * th;
      float g = th * (1.0 + t2 * (u_dist[0] + t2 * (u_dist[1] + t2 * (u_dist[2] + t2 * u_dist[3])))) - rd;
      float dg = 1.0 + t2 * (3.0 * u_dist[0] + t2 * (5.0 * u_dist[1] + t2 * (7.0 * u_dist[2] + t2 * 9.0 * u_dist[3])));
      float step = g / dg;
      th -= step;
      if (abs(step) < 1e-7 * max(th, 1e-3)) break;
    }
    if (!(th > 0.0 && th < 1.5707)) return false;
    x = xd * (tan(th) / rd);
  } else {
    for (int i = 0; i < 30; ++i) {
      vec2 f = Distort(x, D) - xd;
      vec2 step = inverse(D) * f;
      x -= step;
      if (length(step) < 1e-7 * (1.0 + length(x))) break;
    }
    if (length(Distort(x, D) - xd) > 1e-5 * (1.0 + length(xd))) return false;
  }
  Distort(x, D);
  J = inverse(D) * K;
  return true;
}

// Plate point and its pixel gradient (columns ∂q/∂u, ∂q/∂v) at knot k; false behind.
bool Knot(int k, vec2 x, mat2 J, out vec2 q, out mat2 G) {
  mat3 Hk = KnotMap(k);
  vec3 h = Hk * vec3(x, 1.0);
  if (h.z <= 0.0) return false;
  q = h.xy / h.z;
  mat2 M = mat2((Hk[0].xy - q * Hk[0].z) / h.z, (Hk[1].xy - q * Hk[1].z) / h.z);
  G = M * J;
  return true;
}

// Signed distance s (px) of the disc edge, and the edge normal's (max, min) components.
float EdgeDistance(vec2 q, mat2 G, out vec2 ab) {
  vec2 d = q - v_disc.xy;
  float rho = length(d);
  vec2 n = rho > 0.0 ? d / rho : vec2(1.0, 0.0);
  vec2 g = vec2(dot(n, G[0]), dot(n, G[1]));
  float len = length(g);
  vec2 a = abs(g) / len;
  ab = vec2(max(a.x, a.y), min(a.x, a.y));
  return (v_disc.z - rho) / len - len / (24.0 * max(rho, 1e-12));
}

)" PULSEVS_EDGE_COVERAGE R"(
// ∫ c from −h to s (c the edge coverage), for s in [−h, h]; F(h) = h.
float EdgeIntegralInside(float s, float a, float b) {
  float h = 0.5 * (a + b), m = 0.5 * (a - b);
  float b6 = b * b / (6.0 * a);
  if (s <= -m) { float t = h + s; return t * t * t / (6.0 * a * b); }
  if (s <= m) return b6 + 0.5 * (s + m) + (s * s - m * m) / (2.0 * a);
  float t = h - s;
  return s + t * t * t / (6.0 * a * b);
}

float EdgeIntegral(float s, float a, float b) {
  float h = 0.5 * (a + b);
  float c = clamp(s, -h, h);
  return EdgeIntegralInside(c, a, b) + max(s - h, 0.0);
}

// The mean coverage while s moves linearly from s0 to s1, the edge normal's components ab.
float MeanCoverage(float s0, float s1, vec2 ab) {
  float a = ab.x, b = max(ab.y, 1e-4);
  float h = 0.5 * (a + b);
  if (min(s0, s1) >= h) return 1.0;
  if (max(s0, s1) <= -h) return 0.0;
  if (abs(s1 - s0) < 1e-3) return EdgeCoverage(0.5 * (s0 + s1), a, b);
  return (EdgeIntegral(s1, a, b) - EdgeIntegral(s0, a, b)) / (s1 - s0);
}

// The plate point of normalized image point x at knot k (far away when behind the camera).
vec2 PlatePoint(int k, vec2 x) {
  vec3 h = KnotMap(k) * vec3(x, 1.0);
  return h.z > 0.0 ? h.xy / h.z : vec2(1e9);
}

// The plate point at instant t (knot units).
vec2 PlateAt(float t, vec2 x) {
  int k = clamp(int(floor(t)), 0, u_segments - 1);
  return mix(PlatePoint(k, x), PlatePoint(k + 1, x), t - float(k));
}

void main() {
  vec2 uv = gl_FragCoord.xy - 0.5;
  vec2 x;
  mat2 J;
  if (!Undistort(uv, x, J)) discard;
  // The row's window [ta, tb] (fractions of the span), in knot units [a, b].
  float ta = uv.y * u_row_t, tb = ta + u_span_t;
  float a = Warp(ta), b = Warp(tb);
  // The plate point's pixel gradient G, once: at the knot nearest the row's mid-window.
  vec2 q0, ab;
  mat2 G;
  if (!Knot(clamp(int(floor(Warp(0.5 * (ta + tb)) + 0.5)), 0, u_segments), x, J, q0, G)) discard;
  if (u_segments == 0) {
    if (any(greaterThan(abs(q0), u_half))) discard;
    float s = EdgeDistance(q0, G, ab);
    o_color = vec4(u_depth * EdgeCoverage(s, ab.x, max(ab.y, 1e-4)), 0.0, 0.0, 1.0);
    return;
  }
  // The edge frame at mid-window. Inside or outside the disc over the whole window: from
  // mid-window the image moves by at most half the window's pieces times the largest piece
  // (a quarter more for safety).
  vec2 qm = PlateAt(Warp(0.5 * (ta + tb)), x);
  float sm = EdgeDistance(qm, G, ab);
  float reach = 0.5 * (b - a + 2.0) * u_piece_px * 1.25 + 0.75;
  if (sm > reach) {
    o_color = vec4(u_depth, 0.0, 0.0, 1.0);
    return;
  }
  if (sm < -reach) discard;
  // Pieces k0 .. : the window [a, b] cut at the knots; s at each cut once, the edge frame of
  // a piece the mean of its ends', its mean coverage (F₁ − F₀)/(s₁ − s₀) with F the
  // coverage's antiderivative.
  int k0 = clamp(int(floor(a)), 0, u_segments - 1);
  q0 = PlatePoint(k0, x);
  vec2 q1 = PlatePoint(k0 + 1, x), ab1;
  float s0 = EdgeDistance(mix(q0, q1, a - float(k0)), G, ab);
  float c = 0.0;
  if (tb - ta < 1e-7) {
    c = EdgeCoverage(s0, ab.x, max(ab.y, 1e-4));
  } else {
    for (int k = k0; k < u_segments && float(k) < b; ++k) {
      if (k > k0) {
        q0 = q1;
        q1 = PlatePoint(k + 1, x);
      }
      float lo = max(a, float(k)), hi = min(b, float(k + 1));
      float s1 = EdgeDistance(mix(q0, q1, hi - float(k)), G, ab1);
      // Weighted by the time it spans: the fraction of the piece times its duration.
      c += (hi - lo) * (KnotT(k + 1) - KnotT(k)) * MeanCoverage(s0, s1, 0.5 * (ab + ab1));
      s0 = s1;
      ab = ab1;
    }
    c /= (tb - ta);
  }
  o_color = vec4(u_depth * c, 0.0, 0.0, 1.0);
}
)";

}  // namespace

bool AnyDisplayInitialized() {
  std::lock_guard<std::mutex> lock(g_display_mutex);
  return !g_display_users.empty();
}

namespace {

// Marks the loaded Mesa drivers (.../dri/*.so) never to be unloaded: eglTerminate of the last
// display would dlclose them, and LeakSanitizer could then no longer attribute the driver's
// internal allocations to its library (.ci/lsan.supp); a later display skips loading them.
int PinDriver(dl_phdr_info* info, std::size_t, void*) {
  if (info->dlpi_name != nullptr && std::strstr(info->dlpi_name, "/dri/") != nullptr) {
    if (void* h = ::dlopen(info->dlpi_name, RTLD_NOW | RTLD_NOLOAD | RTLD_NODELETE)) ::dlclose(h);
  }
  return 0;
}

}  // namespace

std::unique_lock<std::mutex> HoldDisplayStarts() {
  return std::unique_lock<std::mutex>(g_display_start_mutex);
}

void RegisterIdleRelease(std::function<void()> release) {
  std::lock_guard<std::mutex> lock(g_display_mutex);
  g_idle_releases.push_back(std::move(release));
}

bool ReleaseIdleDisplays() {
  std::vector<std::function<void()>> releases;
  {
    std::lock_guard<std::mutex> lock(g_display_mutex);
    releases = g_idle_releases;
  }
  for (const auto& release : releases) release();  // (destroying a Renderer takes the lock)
  std::lock_guard<std::mutex> lock(g_display_mutex);
  if (g_display_users.empty()) return true;
  ::dl_iterate_phdr(&PinDriver, nullptr);
  for (auto it = g_display_users.begin(); it != g_display_users.end();) {
    if (it->second > 0) {
      ++it;
      continue;
    }
    eglTerminate(it->first);
    it = g_display_users.erase(it);
  }
  if (!g_display_users.empty()) return false;
  eglReleaseThread();  // this thread's EGL state (no context is current: no renderer is alive)
  return true;
}

std::string RendererOptions::Validate() const {
  std::ostringstream os;
  if (!(std::isfinite(near_m) && near_m > 0.0 && std::isfinite(far_m) && far_m > near_m)) {
    os << "clipping planes must satisfy 0 < near < far, got near=" << near_m << " far=" << far_m;
  } else if (background_gray < 0 || background_gray > 255) {
    os << "background gray must be in 0..255, got " << background_gray;
  } else if (!(std::isfinite(lod_bias) && std::abs(lod_bias) <= 4.0)) {
    os << "texture lod bias must be in [-4, 4] mip levels, got " << lod_bias;
  } else if (device_index < -1) {
    os << "device index must be -1 (first) or >= 0, got " << device_index;
  } else {
    return formation.Validate();
  }
  return os.str();
}

DiscPrint DiscPrint::Of(const PlanarTarget& target, int ink_gray, int paper_gray) {
  DiscPrint p;
  p.ink_gray = ink_gray;
  p.paper_gray = paper_gray;
  p.plate_width_m = target.plate_width_m;
  p.plate_height_m = target.plate_height_m;
  for (const auto* list : {&target.features, &target.markers}) {
    for (const TargetFeature& f : *list) {
      if (f.kind != FeatureKind::kDisc) {
        throw InputError("target '" + target.name +
                         "': a disc print needs every mark to be a disc, and one is a corner");
      }
      p.discs.push_back({f.p_TF_T.head<2>(), f.radius_m});
    }
  }
  return p;
}

std::string DiscPrint::Validate() const {
  std::ostringstream os;
  if (ink_gray < 0 || ink_gray > 255 || paper_gray < 0 || paper_gray > 255 ||
      ink_gray >= paper_gray) {
    os << "ink and paper grays must be in 0..255 with ink < paper, got ink " << ink_gray
       << " paper " << paper_gray;
    return os.str();
  }
  if (!(std::isfinite(plate_width_m) && plate_width_m > 0.0 && std::isfinite(plate_height_m) &&
        plate_height_m > 0.0)) {
    os << "plate size must be positive, got " << plate_width_m << " x " << plate_height_m << " m";
    return os.str();
  }
  for (std::size_t i = 0; i < discs.size(); ++i) {
    const Disc& d = discs[i];
    if (!(d.centre_T.allFinite() && std::isfinite(d.radius_m) && d.radius_m > 0.0)) {
      os << "disc " << i << ": expected a finite centre and a positive radius, got centre ("
         << d.centre_T.x() << ", " << d.centre_T.y() << ") radius " << d.radius_m;
      return os.str();
    }
    if (std::abs(d.centre_T.x()) + d.radius_m > 0.5 * plate_width_m ||
        std::abs(d.centre_T.y()) + d.radius_m > 0.5 * plate_height_m) {
      os << "disc " << i << " (centre (" << d.centre_T.x() << ", " << d.centre_T.y()
         << ") m, radius " << d.radius_m << " m) is not on the " << plate_width_m << " x "
         << plate_height_m << " m plate";
      return os.str();
    }
    for (std::size_t j = 0; j < i; ++j) {
      if ((d.centre_T - discs[j].centre_T).norm() < d.radius_m + discs[j].radius_m) {
        os << "discs " << j << " and " << i << " overlap";
        return os.str();
      }
    }
  }
  return os.str();
}

struct Renderer::Impl {
  RendererOptions options;
  GlInfo info;
  EGLDisplay display = EGL_NO_DISPLAY;
  EGLContext context = EGL_NO_CONTEXT;

  // Target.
  GLuint program_scene = 0;
  GLint u_mvp = -1;
  GLuint vao = 0, vbo = 0, texture = 0;
  int vertex_count = 0;

  // Analytic disc print (used when `analytic`; the texture is then not made).
  bool analytic = false;
  DiscPrint print;
  GLuint program_flat = 0, program_disc = 0;
  GLint u_flat_mvp = -1, u_flat_gray = -1, u_disc_mvp = -1, u_disc_hinv = -1;
  GLuint disc_vao = 0, disc_vbo = 0;
  std::vector<float> disc_vertices;  // per frame: 6 vertices a disc, (x, y, cx, cy, r)

  // The timed and lens path (RenderExposure): its two programs, the plate as a fine grid,
  // the discs' screen-space quads, the knots of the current frame.
  struct TimedProgram {
    GLuint id = 0;
    GLint segments = -1, row_t = -1, span_t = -1, intr = -1, model = -1, dist = -1;
    GLint size = -1, maps = -1, half = -1, depth = -1, piece_px = -1;
  };
  TimedProgram timed_plate, timed_disc;
  static TimedProgram LinkTimed(const char* vs, const char* fs);
  GLuint grid_vao = 0, grid_vbo = 0;
  int grid_count = 0, grid_cells = 0;
  GLuint quad_vao = 0, quad_vbo = 0;
  std::vector<float> quad_vertices;  // 6 vertices a disc, (u, v, cx, cy, r)
  std::vector<Pose> knots;           // X_CT at the knot instants, k = 0..K
  std::vector<double> knot_times;    // those instants (s), t₀ first
  double piece_px = 0.0;             // the most a feature point moved between two knots (px)
  std::vector<float> maps, inverse_maps;

  // Framebuffers of the current camera size.
  int width = 0, height = 0;
  int fb_samples = 0;
  GLuint out_fbo = 0, out_rb = 0;    // R8, read back
  GLuint msaa_fbo = 0, msaa_rb = 0;  // multisampled R8 scene, resolved into out_fbo
  bool read_red = true;              // GL_RED/GL_UNSIGNED_BYTE readable
  std::vector<std::uint8_t> rgba;    // fallback readback buffer

  // Image formation after readback (blur, brightness, contrast, noise), on the CPU.
  std::unique_ptr<internal::ImageFormationPass> formation;
  std::mt19937_64 rng;
  // The camera's sensor (camera.sensor), for the camera and formation it was made for; with
  // it, the formation pass runs without noise (optics only) before the photons are counted.
  std::unique_ptr<internal::SensorPass> sensor;
  std::unique_ptr<internal::ImageFormationPass> optics;
  PinholeCamera sensor_camera;
  ImageFormation sensor_formation;

  // Last validated camera (validation only when it changes).
  PinholeCamera camera_ok;
  bool camera_valid = false;

  void CreateContext();
  bool TryDisplay(EGLDisplay d, const std::string& what, std::vector<std::string>* failures);
  void CreatePrograms();
  void EnsureTextureProgram();
  void EnsureDiscPrograms();
  void UploadMesh(std::string_view mesh_obj, const std::string& mesh_name);
  void UpdateDiscQuads(const Eigen::Matrix3d& H);
  void DrawTextured(const Eigen::Matrix4f& mvp);
  void DrawDiscPrint(const Eigen::Matrix4f& mvp, const Eigen::Matrix3d& H);
  void MakeCurrent();
  void EnsureFramebuffers(int w, int h);
  void DestroyFramebuffers();
  void ApplyFormation();
  void CheckCamera(const PinholeCamera& camera);
  bool Lens(const PinholeCamera& camera) const { return camera.HasDistortion(); }
  void BeginFrame(const PinholeCamera& camera);
  void FinishFrame(const PinholeCamera& camera, Image8* out);
  void EnsureSensor(const PinholeCamera& camera);
  void EnsureTimedPrograms();
  void UploadPlateGrid(int cells);
  void PlaceKnots(const Renderer::PoseAtTime& X_CT_at, double t0, double span,
                  const PinholeCamera& camera, const std::vector<double>& breaks);
  void UpdateTimedQuads(const PinholeCamera& camera);
  bool DiscBox(const DiscPrint::Disc& d, const PinholeCamera& camera,
               const std::vector<std::size_t>& sampled, double t_line, double slack,
               Eigen::Vector2d* lo, Eigen::Vector2d* hi) const;
  void SetTimedUniforms(const TimedProgram& p, const PinholeCamera& camera, double span);
  void RenderTimed(const Renderer::PoseAtTime& X_CT_at, double t_end, const PinholeCamera& camera,
                   Image8* out, const std::vector<double>& breaks = {});
};

namespace {

GLuint Compile(GLenum type, const char* src) {
  const GLuint s = glCreateShader(type);
  glShaderSource(s, 1, &src, nullptr);
  glCompileShader(s);
  GLint ok = 0;
  glGetShaderiv(s, GL_COMPILE_STATUS, &ok);
  if (!ok) {
    char log[2048];
    glGetShaderInfoLog(s, sizeof(log), nullptr, log);
    throw RendererError(std::string("glCompileShader failed: ") + log);
  }
  return s;
}

GLuint Link(const char* vs, const char* fs) {
  const GLuint v = Compile(GL_VERTEX_SHADER, vs), f = Compile(GL_FRAGMENT_SHADER, fs);
  const GLuint p = glCreateProgram();
  glAttachShader(p, v);
  glAttachShader(p, f);
  glLinkProgram(p);
  glDeleteShader(v);
  glDeleteShader(f);
  GLint ok = 0;
  glGetProgramiv(p, GL_LINK_STATUS, &ok);
  if (!ok) {
    char log[2048];
    glGetProgramInfoLog(p, sizeof(log), nullptr, log);
    throw RendererError(std::string("glLinkProgram failed: ") + log);
  }
  return p;
}

std::string GlString(GLenum name) {
  const GLubyte* s = glGetString(name);
  return s ? reinterpret_cast<const char*>(s) : "";
}

// Vertices of 5 interleaved floats: attribute 0 the first `first` of them, attribute 1 the
// rest. Creates the vertex array and buffer on first use.
void FillVertexArray(GLuint* vao, GLuint* vbo, const std::vector<float>& vertices, GLenum usage,
                     int first) {
  if (*vao == 0) {
    glGenVertexArrays(1, vao);
    glGenBuffers(1, vbo);
  }
  glBindVertexArray(*vao);
  glBindBuffer(GL_ARRAY_BUFFER, *vbo);
  glBufferData(GL_ARRAY_BUFFER, static_cast<GLsizeiptr>(vertices.size() * sizeof(float)),
               vertices.data(), usage);
  constexpr GLsizei kStride = 5 * sizeof(float);
  glEnableVertexAttribArray(0);
  glVertexAttribPointer(0, first, GL_FLOAT, GL_FALSE, kStride, nullptr);
  glEnableVertexAttribArray(1);
  glVertexAttribPointer(1, 5 - first, GL_FLOAT, GL_FALSE, kStride,
                        reinterpret_cast<const void*>(first * sizeof(float)));
  glBindVertexArray(0);
}

void CheckFramebuffer(const char* what) {
  const GLenum st = glCheckFramebufferStatus(GL_FRAMEBUFFER);
  if (st != GL_FRAMEBUFFER_COMPLETE) {
    std::ostringstream os;
    os << "glCheckFramebufferStatus(" << what << ") = 0x" << std::hex << st
       << " (framebuffer incomplete)";
    throw RendererError(os.str());
  }
}

}  // namespace

bool Renderer::Impl::TryDisplay(EGLDisplay d, const std::string& what,
                                std::vector<std::string>* failures) {
  if (d == EGL_NO_DISPLAY) {
    failures->push_back(EglFailure("eglGetPlatformDisplayEXT(" + what + ")"));
    return false;
  }
  EGLint major = 0, minor = 0;
  if (!eglInitialize(d, &major, &minor)) {
    failures->push_back(EglFailure("eglInitialize(" + what + ")"));
    return false;
  }
  auto fail = [&](const std::string& call) {
    failures->push_back(EglFailure(call + " on " + what));
    TerminateIfUnused(d);
    return false;
  };
  const char* ext = eglQueryString(d, EGL_EXTENSIONS);
  if (!HasExtension(ext, "EGL_KHR_surfaceless_context")) {
    failures->push_back(what + " lacks EGL_KHR_surfaceless_context");
    TerminateIfUnused(d);
    return false;
  }
  if (!eglBindAPI(EGL_OPENGL_ES_API)) return fail("eglBindAPI(EGL_OPENGL_ES_API)");
  EGLConfig config = nullptr;
  if (!HasExtension(ext, "EGL_KHR_no_config_context")) {
    const EGLint attribs[] = {EGL_RENDERABLE_TYPE, EGL_OPENGL_ES3_BIT, EGL_SURFACE_TYPE,
                              EGL_DONT_CARE, EGL_NONE};
    EGLint n = 0;
    if (!eglChooseConfig(d, attribs, &config, 1, &n) || n < 1) {
      return fail("eglChooseConfig(EGL_OPENGL_ES3_BIT)");
    }
  }
  const EGLint ctx_attribs[] = {EGL_CONTEXT_MAJOR_VERSION, 3, EGL_CONTEXT_MINOR_VERSION, 0,
                                EGL_NONE};
  const EGLContext c = eglCreateContext(d, config, EGL_NO_CONTEXT, ctx_attribs);
  if (c == EGL_NO_CONTEXT) return fail("eglCreateContext(OpenGL ES 3.0)");
  if (!eglMakeCurrent(d, EGL_NO_SURFACE, EGL_NO_SURFACE, c)) {
    eglDestroyContext(d, c);
    return fail("eglMakeCurrent(EGL_NO_SURFACE)");
  }
  display = d;
  context = c;
  MarkDisplayUsed(d);
  const char* vendor = eglQueryString(d, EGL_VENDOR);
  const char* version = eglQueryString(d, EGL_VERSION);
  info.egl_vendor = vendor ? vendor : "";
  info.egl_version = version ? version : "";
  return true;
}

namespace {

// What the EGL client library offers before any display exists.
struct EglClient {
  PFNEGLGETPLATFORMDISPLAYEXTPROC get_platform_display = nullptr;
  PFNEGLQUERYDEVICESEXTPROC query_devices = nullptr;
  PFNEGLQUERYDEVICESTRINGEXTPROC query_device_string = nullptr;
  bool has_base = false, has_surfaceless = false, has_device = false;
};

EglClient QueryEglClient(std::vector<std::string>* failures) {
  const char* client = eglQueryString(EGL_NO_DISPLAY, EGL_EXTENSIONS);
  if (client == nullptr) {
    failures->push_back(EglFailure("eglQueryString(EGL_NO_DISPLAY, EGL_EXTENSIONS)"));
  }
  EglClient c;
  c.get_platform_display = reinterpret_cast<PFNEGLGETPLATFORMDISPLAYEXTPROC>(
      eglGetProcAddress("eglGetPlatformDisplayEXT"));
  c.query_devices =
      reinterpret_cast<PFNEGLQUERYDEVICESEXTPROC>(eglGetProcAddress("eglQueryDevicesEXT"));
  c.query_device_string = reinterpret_cast<PFNEGLQUERYDEVICESTRINGEXTPROC>(
      eglGetProcAddress("eglQueryDeviceStringEXT"));
  c.has_base = c.get_platform_display && HasExtension(client, "EGL_EXT_platform_base");
  c.has_surfaceless = c.has_base && HasExtension(client, "EGL_MESA_platform_surfaceless");
  c.has_device = c.has_base && c.query_devices && HasExtension(client, "EGL_EXT_platform_device");
  if (client && !c.has_base) {
    failures->push_back(
        "eglQueryString(EGL_NO_DISPLAY, EGL_EXTENSIONS) lacks EGL_EXT_platform_base");
  }
  return c;
}

struct EglDevices {
  std::vector<EGLDeviceEXT> list;
  std::vector<bool> software;  // EGL_MESA_device_software (llvmpipe)
};

EglDevices ListEglDevices(const EglClient& c, EglPlatform platform,
                          std::vector<std::string>* failures) {
  EglDevices d;
  if (!c.has_device) {
    if (platform != EglPlatform::kSurfaceless) {
      failures->push_back(
          "eglQueryString(EGL_NO_DISPLAY, EGL_EXTENSIONS) lacks EGL_EXT_platform_device");
    }
    return d;
  }
  EGLDeviceEXT list[16];
  EGLint n = 0;
  if (!c.query_devices(16, list, &n)) {
    failures->push_back(EglFailure("eglQueryDevicesEXT"));
    n = 0;
  } else if (n == 0) {
    failures->push_back("eglQueryDevicesEXT found no EGL device");
  }
  for (EGLint i = 0; i < n; ++i) {
    d.list.push_back(list[i]);
    const char* dext =
        c.query_device_string ? c.query_device_string(list[i], EGL_EXTENSIONS) : nullptr;
    d.software.push_back(HasExtension(dext, "EGL_MESA_device_software"));
  }
  return d;
}

[[noreturn]] void ThrowNoDisplay(EglPlatform platform, const std::vector<std::string>& failures) {
  std::string msg =
      std::string("no EGL display for headless rendering (platform ") + NameOf(platform) + "): ";
  for (size_t i = 0; i < failures.size(); ++i) msg += (i ? "; " : "") + failures[i];
  msg +=
      ". Install Mesa's EGL and its software rasteriser (Debian: libegl1 libegl-mesa0 "
      "libgl1-mesa-dri libgles2) or the GPU vendor's EGL driver (NVIDIA: libnvidia-egl / "
      "the driver's EGL ICD); no X or Wayland display is needed.";
  throw RendererError(msg);
}

}  // namespace

// Tries the displays the platform option allows, in its order: a hardware device first
// for kAuto, then Mesa's surfaceless platform, then a software device.
void Renderer::Impl::CreateContext() {
  std::vector<std::string> failures;
  const EglClient client = QueryEglClient(&failures);
  const EglDevices devices = ListEglDevices(client, options.platform, &failures);
  auto try_device = [&](int i) {
    const std::string what = "EGL_PLATFORM_DEVICE_EXT, device " + std::to_string(i) +
                             (devices.software[i] ? " (software)" : "");
    if (TryDisplay(client.get_platform_display(EGL_PLATFORM_DEVICE_EXT, devices.list[i], nullptr),
                   what, &failures)) {
      info.platform = "device";
      return true;
    }
    return false;
  };
  auto try_surfaceless = [&]() {
    if (!client.has_surfaceless) {
      failures.push_back(
          "eglQueryString(EGL_NO_DISPLAY, EGL_EXTENSIONS) lacks EGL_MESA_platform_surfaceless");
      return false;
    }
    if (TryDisplay(client.get_platform_display(EGL_PLATFORM_SURFACELESS_MESA, EGL_DEFAULT_DISPLAY,
                                               nullptr),
                   "EGL_PLATFORM_SURFACELESS_MESA", &failures)) {
      info.platform = "surfaceless";
      return true;
    }
    return false;
  };
  const int nd = static_cast<int>(devices.list.size());
  bool ok = false;
  switch (options.platform) {
    case EglPlatform::kSurfaceless:
      ok = try_surfaceless();
      break;
    case EglPlatform::kDevice:
      if (options.device_index >= nd) {
        failures.push_back("EGL device index " + std::to_string(options.device_index) +
                           " requested, " + std::to_string(nd) + " found");
      } else if (options.device_index >= 0) {
        ok = try_device(options.device_index);
      } else {
        for (int i = 0; i < nd && !ok; ++i) ok = try_device(i);
      }
      break;
    case EglPlatform::kAuto:
      for (int i = 0; i < nd && !ok; ++i) {
        if (!devices.software[i]) ok = try_device(i);
      }
      if (!ok) ok = try_surfaceless();
      for (int i = 0; i < nd && !ok; ++i) {
        if (devices.software[i]) ok = try_device(i);
      }
      break;
  }
  if (!ok) ThrowNoDisplay(options.platform, failures);
  info.gl_vendor = GlString(GL_VENDOR);
  info.gl_renderer = GlString(GL_RENDERER);
  info.gl_version = GlString(GL_VERSION);
  glGetIntegerv(GL_MAX_RENDERBUFFER_SIZE, &info.max_renderbuffer_size);
}

// The GL state every draw shares; the programs are compiled by the first LoadTarget that
// needs them (a run uses one print: the other's compile would be set-up time for nothing).
void Renderer::Impl::CreatePrograms() {
  glDisable(GL_DEPTH_TEST);
  glDisable(GL_CULL_FACE);
  glDisable(GL_DITHER);
  glPixelStorei(GL_PACK_ALIGNMENT, 1);
  glPixelStorei(GL_UNPACK_ALIGNMENT, 1);
}

void Renderer::Impl::EnsureTextureProgram() {
  if (program_scene != 0) return;
  program_scene = Link(kSceneVs, kSceneFs);
  u_mvp = glGetUniformLocation(program_scene, "u_mvp");
  glUseProgram(program_scene);
  glUniform1i(glGetUniformLocation(program_scene, "u_tex"), 0);
}

void Renderer::Impl::EnsureDiscPrograms() {
  if (program_disc != 0) return;
  program_flat = Link(kSceneVs, kFlatFs);
  u_flat_mvp = glGetUniformLocation(program_flat, "u_mvp");
  u_flat_gray = glGetUniformLocation(program_flat, "u_gray");
  program_disc = Link(kDiscVs, kDiscFs);
  u_disc_mvp = glGetUniformLocation(program_disc, "u_mvp");
  u_disc_hinv = glGetUniformLocation(program_disc, "u_hinv");
}

void Renderer::Impl::MakeCurrent() {
  if (eglGetCurrentContext() != context) {
    if (!eglMakeCurrent(display, EGL_NO_SURFACE, EGL_NO_SURFACE, context)) {
      throw RendererError(EglFailure("eglMakeCurrent"));
    }
  }
}

void Renderer::Impl::DestroyFramebuffers() {
  const GLuint fbos[] = {out_fbo, msaa_fbo};
  glDeleteFramebuffers(2, fbos);
  const GLuint rbs[] = {out_rb, msaa_rb};
  glDeleteRenderbuffers(2, rbs);
  out_fbo = msaa_fbo = out_rb = msaa_rb = 0;
  width = height = 0;
}

void Renderer::Impl::EnsureFramebuffers(int w, int h) {
  int samples = options.formation.msaa_samples > 1 ? options.formation.msaa_samples : 0;
  if (w == width && h == height && samples == fb_samples) return;
  DestroyFramebuffers();
  GLint max_rb = 0;
  glGetIntegerv(GL_MAX_RENDERBUFFER_SIZE, &max_rb);
  if (w > max_rb || h > max_rb) {
    throw InputError("camera image " + std::to_string(w) + "x" + std::to_string(h) +
                     " exceeds the GL maximum renderbuffer size " + std::to_string(max_rb));
  }
  if (const std::string p = options.formation.FrameProblem(w, h); !p.empty()) {
    throw InputError("camera image: " + p);
  }
  glGenFramebuffers(1, &out_fbo);
  glGenRenderbuffers(1, &out_rb);
  glBindRenderbuffer(GL_RENDERBUFFER, out_rb);
  glRenderbufferStorage(GL_RENDERBUFFER, GL_R8, w, h);
  glBindFramebuffer(GL_FRAMEBUFFER, out_fbo);
  glFramebufferRenderbuffer(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_RENDERBUFFER, out_rb);
  CheckFramebuffer("R8 output");
  GLint fmt = 0, type = 0;
  glGetIntegerv(GL_IMPLEMENTATION_COLOR_READ_FORMAT, &fmt);
  glGetIntegerv(GL_IMPLEMENTATION_COLOR_READ_TYPE, &type);
  read_red = fmt == GL_RED && type == GL_UNSIGNED_BYTE;
  if (!read_red) rgba.resize(static_cast<size_t>(w) * h * 4);

  if (samples > 0) {
    GLint max_samples = 0;
    glGetInternalformativ(GL_RENDERBUFFER, GL_R8, GL_SAMPLES, 1, &max_samples);
    if (max_samples < 2) throw InputError("MSAA is not supported by this driver for R8");
    samples = std::min(samples, max_samples);
    glGenFramebuffers(1, &msaa_fbo);
    glGenRenderbuffers(1, &msaa_rb);
    glBindRenderbuffer(GL_RENDERBUFFER, msaa_rb);
    glRenderbufferStorageMultisample(GL_RENDERBUFFER, samples, GL_R8, w, h);
    glBindFramebuffer(GL_FRAMEBUFFER, msaa_fbo);
    glFramebufferRenderbuffer(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_RENDERBUFFER, msaa_rb);
    CheckFramebuffer("multisampled scene");
  }
  width = w;
  height = h;
  fb_samples = options.formation.msaa_samples > 1 ? options.formation.msaa_samples : 0;
}

void Renderer::Impl::ApplyFormation() {
  rng.seed(options.formation.seed);
  formation.reset();
  if (options.formation.PostProcess()) {
    formation = std::make_unique<internal::ImageFormationPass>(options.formation);
  }
}

void Renderer::Impl::CheckCamera(const PinholeCamera& c) {
  if (camera_valid && c == camera_ok) return;
  camera_valid = false;
  const std::string problem = c.Validate();
  if (!problem.empty()) throw InputError("camera: " + problem);
  if (c.HasDistortion() && !analytic) {
    throw InputError(
        "camera: lens distortion (distortion_coefficients not all zero) is rendered for the "
        "analytic disc print only, and this target is a texture; use print: discs or an "
        "undistorted camera");
  }
  if (c.HasDistortion() && c.distortion.size() > 5) {
    for (std::size_t i = 5; i < c.distortion.size(); ++i) {
      if (c.distortion[i] != 0.0) {
        throw InputError("camera: distortion coefficient " + std::to_string(i) +
                         " (OpenCV's rational and thin-prism terms) is not rendered; got " +
                         std::to_string(c.distortion[i]));
      }
    }
  }
  camera_ok = c;
  camera_valid = true;
}

Renderer::Renderer(const RendererOptions& options) : impl_(std::make_unique<Impl>()) {
  const std::string problem = options.Validate();
  if (!problem.empty()) throw InputError("renderer options: " + problem);
  impl_->options = options;
  {
    const std::lock_guard<std::mutex> starting(g_display_start_mutex);
    impl_->CreateContext();
  }
  impl_->CreatePrograms();
  impl_->ApplyFormation();
}

void Renderer::ReleaseFromThread() {
  const Impl& m = *impl_;
  if (m.display != EGL_NO_DISPLAY && eglGetCurrentContext() == m.context) {
    eglMakeCurrent(m.display, EGL_NO_SURFACE, EGL_NO_SURFACE, EGL_NO_CONTEXT);
  }
}

Renderer::~Renderer() {
  Impl& m = *impl_;
  if (m.display == EGL_NO_DISPLAY) return;
  if (eglMakeCurrent(m.display, EGL_NO_SURFACE, EGL_NO_SURFACE, m.context)) {
    m.DestroyFramebuffers();
    glDeleteProgram(m.program_scene);
    glDeleteProgram(m.program_flat);
    glDeleteProgram(m.program_disc);
    glDeleteProgram(m.timed_plate.id);
    glDeleteProgram(m.timed_disc.id);
    const GLuint timed_buffers[] = {m.grid_vbo, m.quad_vbo};
    glDeleteBuffers(2, timed_buffers);
    const GLuint timed_vaos[] = {m.grid_vao, m.quad_vao};
    glDeleteVertexArrays(2, timed_vaos);
    const GLuint buffers[] = {m.vbo, m.disc_vbo};
    glDeleteBuffers(2, buffers);
    glDeleteTextures(1, &m.texture);
    const GLuint vaos[] = {m.vao, m.disc_vao};
    glDeleteVertexArrays(2, vaos);
  }
  eglMakeCurrent(m.display, EGL_NO_SURFACE, EGL_NO_SURFACE, EGL_NO_CONTEXT);
  eglDestroyContext(m.display, m.context);
  MarkDisplayUnused(m.display);
}

void Renderer::Impl::UploadMesh(std::string_view mesh_obj, const std::string& mesh_name) {
  const internal::MeshData mesh = internal::LoadMesh(mesh_obj, mesh_name);
  FillVertexArray(&vao, &vbo, mesh.vertices, GL_STATIC_DRAW, 3);
  vertex_count = mesh.vertex_count;
}

void Renderer::LoadTarget(std::string_view mesh_obj, const DiscPrint& print,
                          const std::string& mesh_name, const std::string& print_name) {
  const std::string problem = print.Validate();
  if (!problem.empty()) throw InputError(print_name + ": " + problem);
  Impl& m = *impl_;
  m.MakeCurrent();
  m.UploadMesh(mesh_obj, mesh_name);
  m.EnsureDiscPrograms();
  glDeleteTextures(1, &m.texture);  // no texture: the print is shaded
  m.texture = 0;
  m.analytic = true;
  m.print = print;
  m.grid_count = 0;  // the lens path's plate grid, made for this plate on first use
  m.disc_vertices.assign(print.discs.size() * 6 * 5, 0.0f);  // filled per frame
  FillVertexArray(&m.disc_vao, &m.disc_vbo, m.disc_vertices, GL_DYNAMIC_DRAW, 2);
  glUseProgram(m.program_flat);
  glUniform1f(m.u_flat_gray, static_cast<float>(print.paper_gray) / 255.0f);
  glUseProgram(m.program_disc);
  glUniform2f(glGetUniformLocation(m.program_disc, "u_half"),
              static_cast<float>(0.5 * print.plate_width_m),
              static_cast<float>(0.5 * print.plate_height_m));
  glUniform1f(glGetUniformLocation(m.program_disc, "u_depth"),
              static_cast<float>(print.paper_gray - print.ink_gray) / 255.0f);
}

// Each disc's quad: its square grown by δ ≥ one pixel footprint (the largest plate
// distance a pixel spans, 1/σ_min of ∂u/∂x, at the grown square's corners, twice), so it
// holds every pixel the disc edge touches (coverage vanishes beyond 0.71 px).
void Renderer::Impl::UpdateDiscQuads(const Eigen::Matrix3d& H) {
  float* v = disc_vertices.data();
  for (const DiscPrint::Disc& d : print.discs) {
    const double r = d.radius_m;
    double grow = 0.0;
    for (int pass = 0; pass < 2; ++pass) {
      double footprint = 0.0;
      const double e = r + grow;
      for (const Eigen::Vector2d& corner : {Eigen::Vector2d(-e, -e), Eigen::Vector2d(e, -e),
                                            Eigen::Vector2d(e, e), Eigen::Vector2d(-e, e)}) {
        const Eigen::Vector2d p = d.centre_T + corner;
        const double w = H(2, 0) * p.x() + H(2, 1) * p.y() + H(2, 2);
        const Eigen::Matrix2d J = HomographyJacobian(H, p);
        const Eigen::Matrix2d G = J.transpose() * J;
        const double half_trace = 0.5 * (G(0, 0) + G(1, 1));
        const double lmin = half_trace - std::hypot(0.5 * (G(0, 0) - G(1, 1)), G(0, 1));
        // Behind the camera or seen edge-on: no bound; a quad of twice the disc's size.
        footprint = std::max(footprint, (w > 0.0 && lmin > 0.0) ? 1.0 / std::sqrt(lmin) : r);
      }
      grow = footprint;
    }
    const double e = r + grow;
    const double xs[6] = {-e, e, e, -e, e, -e}, ys[6] = {-e, -e, e, -e, e, e};
    for (int k = 0; k < 6; ++k) {
      *v++ = static_cast<float>(d.centre_T.x() + xs[k]);
      *v++ = static_cast<float>(d.centre_T.y() + ys[k]);
      *v++ = static_cast<float>(d.centre_T.x());
      *v++ = static_cast<float>(d.centre_T.y());
      *v++ = static_cast<float>(r);
    }
  }
}

void Renderer::LoadTarget(std::string_view mesh_obj, const Image8& tex,
                          std::optional<double> lod_bias, const std::string& mesh_name,
                          const std::string& texture_path) {
  if (lod_bias && !(std::isfinite(*lod_bias) && std::abs(*lod_bias) <= 4.0)) {
    throw InputError(texture_path + ": texture lod bias must be in [-4, 4] mip levels, got " +
                     std::to_string(*lod_bias));
  }
  if (tex.width <= 0 || tex.height <= 0 || tex.channels != 1 ||
      tex.data.size() != static_cast<std::size_t>(tex.width) * tex.height) {
    throw InputError(texture_path + ": expected a non-empty 8-bit gray texture, got " +
                     std::to_string(tex.width) + "x" + std::to_string(tex.height) + "x" +
                     std::to_string(tex.channels));
  }
  Impl& m = *impl_;
  m.MakeCurrent();
  GLint max_tex = 0;
  glGetIntegerv(GL_MAX_TEXTURE_SIZE, &max_tex);
  if (tex.width > max_tex || tex.height > max_tex) {
    throw InputError(texture_path + ": texture " + std::to_string(tex.width) + "x" +
                     std::to_string(tex.height) + " exceeds GL_MAX_TEXTURE_SIZE " +
                     std::to_string(max_tex));
  }
  m.UploadMesh(mesh_obj, mesh_name);
  m.EnsureTextureProgram();
  m.analytic = false;
  glUseProgram(m.program_scene);
  glUniform1f(glGetUniformLocation(m.program_scene, "u_lod_bias"),
              static_cast<float>(lod_bias.value_or(m.options.lod_bias)));

  // Recreate the texture object: immutable storage cannot be resized.
  glDeleteTextures(1, &m.texture);
  glGenTextures(1, &m.texture);
  glBindTexture(GL_TEXTURE_2D, m.texture);
  int levels = 1;
  for (int s = std::max(tex.width, tex.height); s > 1; s >>= 1) ++levels;
  glTexStorage2D(GL_TEXTURE_2D, levels, GL_R8, tex.width, tex.height);
  glTexSubImage2D(GL_TEXTURE_2D, 0, 0, 0, tex.width, tex.height, GL_RED, GL_UNSIGNED_BYTE,
                  tex.data.data());
  glGenerateMipmap(GL_TEXTURE_2D);
  glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, GL_LINEAR_MIPMAP_LINEAR);
  glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, GL_LINEAR);
  glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_S, GL_CLAMP_TO_EDGE);
  glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_T, GL_CLAMP_TO_EDGE);
  const GLenum err = glGetError();
  if (err != GL_NO_ERROR) {
    std::ostringstream os;
    os << texture_path << ": uploading the texture failed (GL error 0x" << std::hex << err << ")";
    throw RendererError(os.str());
  }
}

void Renderer::Impl::DrawTextured(const Eigen::Matrix4f& mvp) {
  glUseProgram(program_scene);
  glUniformMatrix4fv(u_mvp, 1, GL_FALSE, mvp.data());
  glActiveTexture(GL_TEXTURE0);
  glBindTexture(GL_TEXTURE_2D, texture);
  glBindVertexArray(vao);
  glDrawArrays(GL_TRIANGLES, 0, vertex_count);
}

// The plate in the paper's gray, then the discs' ink subtracted (dst − src).
void Renderer::Impl::DrawDiscPrint(const Eigen::Matrix4f& mvp, const Eigen::Matrix3d& H) {
  glUseProgram(program_flat);
  glUniformMatrix4fv(u_flat_mvp, 1, GL_FALSE, mvp.data());
  glBindVertexArray(vao);
  glDrawArrays(GL_TRIANGLES, 0, vertex_count);
  if (print.discs.empty()) return;
  UpdateDiscQuads(H);
  const Eigen::Matrix3f hinv = H.inverse().cast<float>();  // column-major, as GL expects
  glUseProgram(program_disc);
  glUniformMatrix4fv(u_disc_mvp, 1, GL_FALSE, mvp.data());
  glUniformMatrix3fv(u_disc_hinv, 1, GL_FALSE, hinv.data());
  glBindVertexArray(disc_vao);
  glBindBuffer(GL_ARRAY_BUFFER, disc_vbo);
  glBufferSubData(GL_ARRAY_BUFFER, 0, static_cast<GLsizeiptr>(disc_vertices.size() * sizeof(float)),
                  disc_vertices.data());
  glEnable(GL_BLEND);
  glBlendEquation(GL_FUNC_REVERSE_SUBTRACT);
  glBlendFunc(GL_ONE, GL_ONE);
  glDrawArrays(GL_TRIANGLES, 0, static_cast<GLsizei>(6 * print.discs.size()));
  glDisable(GL_BLEND);
}

void Renderer::Impl::BeginFrame(const PinholeCamera& camera) {
  if (vertex_count == 0) throw InputError("renderer: no target loaded (call LoadTarget)");
  CheckCamera(camera);
  MakeCurrent();
  EnsureFramebuffers(camera.width, camera.height);
  const GLuint draw_fbo = msaa_fbo ? msaa_fbo : out_fbo;
  glBindFramebuffer(GL_FRAMEBUFFER, draw_fbo);
  glViewport(0, 0, camera.width, camera.height);
  const float bg = static_cast<float>(options.background_gray) / 255.0f;
  glClearColor(bg, bg, bg, 1.0f);
  glClear(GL_COLOR_BUFFER_BIT);
}

// The sensor pass of the camera (and the noise-free optics before it), made again when the
// camera or the image formation changes.
void Renderer::Impl::EnsureSensor(const PinholeCamera& camera) {
  if (sensor && camera == sensor_camera && options.formation == sensor_formation) return;
  const ImageFormation& f = options.formation;
  if (f.noise_sigma > 0.0) {
    throw InputError("camera: its sensor: section models the noise; noise_sigma must be 0, got " +
                     settings::NumberText(f.noise_sigma));
  }
  if (!(f.exposure_time_s > 0.0)) {
    throw InputError(
        "camera: its sensor: section counts photons over the exposure; exposure_time_s must be "
        "> 0, got " +
        settings::NumberText(f.exposure_time_s));
  }
  sensor = std::make_unique<internal::SensorPass>(*camera.sensor, f.irradiance_w_m2,
                                                  f.exposure_time_s, camera.width, camera.height);
  optics.reset();
  if (f.PostProcess()) optics = std::make_unique<internal::ImageFormationPass>(f);
  sensor_camera = camera;
  sensor_formation = f;
}

// Resolves, reads back and forms the image.
void Renderer::Impl::FinishFrame(const PinholeCamera& camera, Image8* out) {
  const int w = width, h = height;
  if (msaa_fbo) {
    glBindFramebuffer(GL_READ_FRAMEBUFFER, msaa_fbo);
    glBindFramebuffer(GL_DRAW_FRAMEBUFFER, out_fbo);
    glBlitFramebuffer(0, 0, w, h, 0, 0, w, h, GL_COLOR_BUFFER_BIT, GL_NEAREST);
  }
  glBindFramebuffer(GL_READ_FRAMEBUFFER, out_fbo);
  out->Resize(w, h, 1);
  if (read_red) {
    glReadPixels(0, 0, w, h, GL_RED, GL_UNSIGNED_BYTE, out->data.data());
  } else {
    glReadPixels(0, 0, w, h, GL_RGBA, GL_UNSIGNED_BYTE, rgba.data());
    const size_t n = static_cast<size_t>(w) * h;
    for (size_t i = 0; i < n; ++i) out->data[i] = rgba[4 * i];
  }
  if (camera.sensor) {
    EnsureSensor(camera);
    const std::uint64_t frame_seed = rng();
    if (optics) optics->Apply(frame_seed, out);
    sensor->Apply(frame_seed, out);
    return;
  }
  if (formation) formation->Apply(rng(), out);
}

void Renderer::Render(const Pose& X_CT, const PinholeCamera& camera, Image8* out) {
  PULSEVS_CHECK(out != nullptr);
  Impl& m = *impl_;
  if (m.analytic && m.Lens(camera)) {
    m.RenderTimed([&X_CT](double) { return X_CT; }, 0.0, camera, out);
    return;
  }
  m.BeginFrame(camera);
  const Eigen::Matrix4d P = GlProjection(camera, m.options.near_m, m.options.far_m);
  Eigen::Matrix4d X = Eigen::Matrix4d::Identity();
  X.topLeftCorner<3, 3>() = X_CT.rotation();
  X.topRightCorner<3, 1>() = X_CT.translation();
  const Eigen::Matrix4f mvp = (P * X).cast<float>();  // column-major, as GL expects
  if (m.analytic) {
    m.DrawDiscPrint(mvp, PlaneToPixelHomography(X_CT, camera));
  } else {
    m.DrawTextured(mvp);
  }
  m.FinishFrame(camera, out);
}

void Renderer::RenderExposure(const PoseAtTime& X_CT_at, double t_end, const PinholeCamera& camera,
                              Image8* out, const std::vector<double>& breaks) {
  PULSEVS_CHECK(out != nullptr);
  Impl& m = *impl_;
  const bool timed = m.options.formation.Timed(camera.height);
  if (!timed && !m.Lens(camera)) {
    Render(X_CT_at(t_end), camera, out);
    return;
  }
  if (!m.analytic) {
    throw InputError(
        "renderer: an exposure over time or a rolling shutter is rendered for the analytic disc "
        "print only, and this target is a texture; use print: discs, or exposure_time_s 0 and a "
        "global shutter");
  }
  m.RenderTimed(X_CT_at, t_end, camera, out, breaks);
}

namespace {

// The plate grid's cells per side: fine through a lens (its edges bend), a few under a
// rolling shutter (each vertex takes its own row's instant), one otherwise.
int PlateGridCells(const PinholeCamera& camera, const ImageFormation& f) {
  if (camera.HasDistortion()) return 8;
  return f.shutter == Shutter::kRolling && f.readout_s > 0.0 ? 8 : 1;
}
// The largest feature motion (px) a knot piece may hold: within a piece each pixel's plate
// point moves linearly in time, exact for a constant image velocity, and off by at most an
// eighth of this at a velocity step (a pulse edge) inside the piece.
// (The edge's signed distance is also taken linear over a piece: its error is the chord's
// sagitta, step² / (8 ρ), 0.002 px for a 14 px disc, which a 1 px step would make 0.009 px:
// 2.3 gray levels at the edge.)
constexpr double kKnotStepPx = 0.5;

GLint Uniform(GLuint program, const char* name) { return glGetUniformLocation(program, name); }

}  // namespace

Renderer::Impl::TimedProgram Renderer::Impl::LinkTimed(const char* vs, const char* fs) {
  TimedProgram p;
  p.id = Link(vs, fs);
  p.segments = Uniform(p.id, "u_segments");
  p.row_t = Uniform(p.id, "u_row_t");
  p.span_t = Uniform(p.id, "u_span_t");
  p.intr = Uniform(p.id, "u_intr");
  p.model = Uniform(p.id, "u_model");
  p.dist = Uniform(p.id, "u_dist");
  p.size = Uniform(p.id, "u_size");
  p.maps = Uniform(p.id, "u_knots");
  p.half = Uniform(p.id, "u_half");
  p.depth = Uniform(p.id, "u_depth");
  p.piece_px = Uniform(p.id, "u_piece_px");
  return p;
}

namespace {

// The shader's lens model: 0 none, 1 plumb_bob / radtan, 2 equidistant.
int LensModel(const PinholeCamera& c) {
  if (!c.HasDistortion()) return 0;
  return c.distortion_model == "equidistant" ? 2 : 1;
}

// The map from the plane z = 0 of T to the normalized image plane of C, [r1 r2 p] (or its
// inverse), as three columns of four floats appended to *out, the first column's fourth
// the knot's time `tau` (the shaders' u_knots).
void AppendPlaneMap(const Pose& X_CT, bool inverse, double tau, std::vector<float>* out) {
  Eigen::Matrix3d M;
  M.col(0) = X_CT.rotation().col(0);
  M.col(1) = X_CT.rotation().col(1);
  M.col(2) = X_CT.translation();
  const Eigen::Matrix3f f = (inverse ? Eigen::Matrix3d(M.inverse()) : M).cast<float>();
  for (int c = 0; c < 3; ++c) {
    out->insert(out->end(), {f(0, c), f(1, c), f(2, c), c == 0 ? static_cast<float>(tau) : 0.0f});
  }
}

}  // namespace

namespace {

// The knot instants: `pieces` equal pieces of [t0, t0 + span], and every break inside it (an
// instant where the motion's velocity may jump: a pulse edge), merged where they coincide;
// at most kMaxKnots, thinned evenly by index beyond that.
std::vector<double> KnotTimes(double t0, double span, int pieces,
                              const std::vector<double>& breaks) {
  std::vector<double> t;
  for (int k = 0; k <= pieces; ++k) t.push_back(pieces == 0 ? t0 : t0 + span * k / pieces);
  if (pieces == 0) return t;
  const double eps = 1e-9 * span;
  for (const double b : breaks) {
    if (b > t0 + eps && b < t0 + span - eps) t.push_back(b);
  }
  std::sort(t.begin(), t.end());
  t.erase(std::unique(t.begin(), t.end(), [eps](double a, double b) { return b - a <= eps; }),
          t.end());
  if (t.size() > static_cast<std::size_t>(Renderer::kMaxKnots)) {
    std::vector<double> kept;
    const double last = static_cast<double>(t.size() - 1);
    for (int i = 0; i < Renderer::kMaxKnots; ++i) {
      kept.push_back(
          t[static_cast<std::size_t>(std::lround(last * i / (Renderer::kMaxKnots - 1)))]);
    }
    t = kept;
  }
  return t;
}

// The instant at which the cumulative `path` (at instants `t`, non-decreasing) reaches `s`:
// linear within each interval (the first instant of a still stretch).
double ArcLengthTime(const std::vector<double>& t, const std::vector<double>& path, double s) {
  for (std::size_t i = 1; i < t.size(); ++i) {
    if (path[i] >= s) {
      const double d = path[i] - path[i - 1];
      return d > 0.0 ? t[i - 1] + (t[i] - t[i - 1]) * (s - path[i - 1]) / d : t[i - 1];
    }
  }
  return t.back();
}

// The largest pixel motion between consecutive knots of the discs' centres and rim points.
double LargestStep(const std::vector<Pose>& knots, const DiscPrint& print,
                   const PinholeCamera& camera) {
  double step = 0.0;
  for (const DiscPrint::Disc& d : print.discs) {
    for (const Eigen::Vector2d& o :
         {Eigen::Vector2d(0, 0), Eigen::Vector2d(d.radius_m, 0), Eigen::Vector2d(-d.radius_m, 0),
          Eigen::Vector2d(0, d.radius_m), Eigen::Vector2d(0, -d.radius_m)}) {
      const Eigen::Vector3d p_T(d.centre_T.x() + o.x(), d.centre_T.y() + o.y(), 0.0);
      for (std::size_t k = 1; k < knots.size(); ++k) {
        const Eigen::Vector3d a = knots[k - 1] * p_T, b = knots[k] * p_T;
        if (a.z() <= 0.0 || b.z() <= 0.0) return 1e9;
        step = std::max(step, (DistortedPixel(camera, b) - DistortedPixel(camera, a)).norm());
      }
    }
  }
  return std::isfinite(step) ? step : 1e9;
}

}  // namespace

void Renderer::Impl::EnsureTimedPrograms() {
  if (timed_disc.id != 0) return;
  timed_plate = LinkTimed(kTimedPlateVs, kFlatFs);
  timed_disc = LinkTimed(kTimedDiscVs, kTimedDiscFs);
}

void Renderer::Impl::UploadPlateGrid(int cells) {
  std::vector<float> v;
  const double w = print.plate_width_m, h = print.plate_height_m;
  auto corner = [&](int i, int j) {
    v.push_back(static_cast<float>(-0.5 * w + w * i / cells));
    v.push_back(static_cast<float>(-0.5 * h + h * j / cells));
  };
  for (int j = 0; j < cells; ++j) {
    for (int i = 0; i < cells; ++i) {
      for (const auto& [di, dj] : {std::pair{0, 0}, {1, 0}, {1, 1}, {0, 0}, {1, 1}, {0, 1}}) {
        corner(i + di, j + dj);
      }
    }
  }
  if (grid_vao == 0) {
    glGenVertexArrays(1, &grid_vao);
    glGenBuffers(1, &grid_vbo);
  }
  glBindVertexArray(grid_vao);
  glBindBuffer(GL_ARRAY_BUFFER, grid_vbo);
  glBufferData(GL_ARRAY_BUFFER, static_cast<GLsizeiptr>(v.size() * sizeof(float)), v.data(),
               GL_STATIC_DRAW);
  glEnableVertexAttribArray(0);
  glVertexAttribPointer(0, 2, GL_FLOAT, GL_FALSE, 2 * sizeof(float), nullptr);
  glBindVertexArray(0);
  grid_count = static_cast<int>(v.size() / 2);
  grid_cells = cells;
}

// Knots over [t0, t0 + span] at equal steps of feature motion (at most kKnotStepPx each),
// and at every break: the motion is probed at 32 equal sub-intervals and at the breaks, its
// path (the largest of the discs' centres' and rims' image motions, through the lens) summed
// along them and inverted, so that a pulse, which moves the image in a fraction of the
// window, gets its knots where it moves.
void Renderer::Impl::PlaceKnots(const Renderer::PoseAtTime& X_CT_at, double t0, double span,
                                const PinholeCamera& camera, const std::vector<double>& breaks) {
  knots.clear();
  std::vector<double> times = {t0};
  if (span > 0.0) {
    constexpr int kProbe = 32;
    const std::vector<double> probe_t = KnotTimes(t0, span, kProbe, breaks);
    std::vector<Pose> probe;
    for (const double t : probe_t) probe.push_back(X_CT_at(t));
    std::vector<double> path = {0.0};  // cumulative, at each probe
    for (std::size_t i = 1; i < probe.size(); ++i) {
      path.push_back(path.back() + LargestStep({probe[i - 1], probe[i]}, print, camera));
    }
    const int pieces = std::clamp(static_cast<int>(std::ceil(path.back() / kKnotStepPx)), 1,
                                  Renderer::kMaxKnots - 1);
    std::vector<double> cuts;
    for (int k = 1; k < pieces; ++k)
      cuts.push_back(ArcLengthTime(probe_t, path, path.back() * k / pieces));
    for (const double b : breaks) cuts.push_back(b);
    times = KnotTimes(t0, span, 1, cuts);
  }
  knot_times = times;
  for (const double t : knot_times) knots.push_back(X_CT_at(t));
  piece_px = LargestStep(knots, print, camera);
}

// Each disc's quad: the pixel bounding box of its boundary (a circumscribed 12-gon) at
// the knots (at most 17 of them, the last always), through the lens, grown by 1.5 px
// (coverage vanishes 0.71 px out; the margin also holds the boundary's bend between polygon
// corners) and by the motion between the knots sampled. Under a rolling shutter a point
// counts only at the knots its row's window holds (with that motion's time to spare).
void Renderer::Impl::UpdateTimedQuads(const PinholeCamera& camera) {
  quad_vertices.clear();
  const std::size_t stride = (knots.size() + 15) / 16;
  std::vector<std::size_t> sampled;
  for (std::size_t k = 0; k < knots.size(); k += stride) sampled.push_back(k);
  if (sampled.back() + 1 != knots.size()) sampled.push_back(knots.size() - 1);
  const ImageFormation& f = options.formation;
  const double t_line = f.LineTime(camera.height);
  const double slack = knots.size() > 1 ? 2.0 * static_cast<double>(stride) *
                                              (knot_times.back() - knot_times.front()) /
                                              static_cast<double>(knots.size() - 1)
                                        : 0.0;
  for (const DiscPrint::Disc& d : print.discs) {
    Eigen::Vector2d lo, hi;
    bool any = DiscBox(d, camera, sampled, t_line, slack, &lo, &hi);
    if (!any) any = DiscBox(d, camera, sampled, 0.0, 0.0, &lo, &hi);
    const Eigen::Vector2d size(camera.width, camera.height);
    const double margin = 1.5 + static_cast<double>(stride - 1) * piece_px;
    lo = (lo.array() - margin).max(-1.0).min(size.array()).matrix();
    hi = (hi.array() + margin).max(-1.0).min(size.array()).matrix();
    if (!any) hi = lo;
    const double us[6] = {lo.x(), hi.x(), hi.x(), lo.x(), hi.x(), lo.x()};
    const double vs[6] = {lo.y(), lo.y(), hi.y(), lo.y(), hi.y(), hi.y()};
    for (int k = 0; k < 6; ++k) {
      for (const double value : {us[k], vs[k], d.centre_T.x(), d.centre_T.y(), d.radius_m}) {
        quad_vertices.push_back(static_cast<float>(value));
      }
    }
  }
}

// The box of disc d's boundary over the sampled knots; with t_line > 0 a boundary point
// counts at a knot only if the knot's time lies in its row's window (± slack). False if no
// point counted.
bool Renderer::Impl::DiscBox(const DiscPrint::Disc& d, const PinholeCamera& camera,
                             const std::vector<std::size_t>& sampled, double t_line, double slack,
                             Eigen::Vector2d* lo, Eigen::Vector2d* hi) const {
  constexpr int kSides = 12;
  const double grow = 1.0 / std::cos(M_PI / kSides);
  const double t_exp = options.formation.exposure_time_s;
  *lo = Eigen::Vector2d::Constant(1e30);
  *hi = Eigen::Vector2d::Constant(-1e30);
  bool any = false;
  for (const std::size_t k : sampled) {
    const double t = knot_times[k] - knot_times.front();
    for (int i = 0; i < kSides; ++i) {
      const double phi = 2.0 * M_PI * i / kSides;
      const Eigen::Vector3d p_T(d.centre_T.x() + grow * d.radius_m * std::cos(phi),
                                d.centre_T.y() + grow * d.radius_m * std::sin(phi), 0.0);
      const Eigen::Vector3d p_C = knots[k] * p_T;
      if (!(p_C.z() > 0.0)) continue;
      const Eigen::Vector2d uv = DistortedPixel(camera, p_C);
      if (!uv.allFinite()) continue;
      const double start = uv.y() * t_line;
      if (t_line > 0.0 && (t < start - slack || t > start + t_exp + slack)) continue;
      *lo = lo->cwiseMin(uv);
      *hi = hi->cwiseMax(uv);
      any = true;
    }
  }
  return any;
}

void Renderer::Impl::SetTimedUniforms(const TimedProgram& p, const PinholeCamera& camera,
                                      double span) {
  glUseProgram(p.id);
  const int pieces = static_cast<int>(knots.size()) - 1;
  const ImageFormation& f = options.formation;
  glUniform1i(p.segments, pieces);
  glUniform1f(p.row_t, pieces > 0 ? static_cast<float>(f.LineTime(camera.height) / span) : 0.0f);
  glUniform1f(p.span_t, pieces > 0 ? static_cast<float>(f.exposure_time_s / span) : 0.0f);
  glUniform4f(p.intr, static_cast<float>(camera.fx), static_cast<float>(camera.fy),
              static_cast<float>(camera.cx), static_cast<float>(camera.cy));
  glUniform1i(p.model, LensModel(camera));
  float dist[5] = {0, 0, 0, 0, 0};
  for (std::size_t i = 0; i < std::min<std::size_t>(5, camera.distortion.size()); ++i) {
    dist[i] = static_cast<float>(camera.distortion[i]);
  }
  glUniform1fv(p.dist, 5, dist);
  glUniform2f(p.size, static_cast<float>(camera.width), static_cast<float>(camera.height));
}

void Renderer::Impl::RenderTimed(const Renderer::PoseAtTime& X_CT_at, double t_end,
                                 const PinholeCamera& camera, Image8* out,
                                 const std::vector<double>& breaks) {
  BeginFrame(camera);
  EnsureTimedPrograms();
  const int cells = PlateGridCells(camera, options.formation);
  if (grid_count == 0 || cells != grid_cells) UploadPlateGrid(cells);
  const double span = options.formation.Span(camera.height);
  PlaceKnots(X_CT_at, t_end - span, span, camera, breaks);
  maps.clear();
  inverse_maps.clear();
  for (std::size_t k = 0; k < knots.size(); ++k) {
    const double tau = span > 0.0 ? (knot_times[k] - knot_times.front()) / span : 0.0;
    AppendPlaneMap(knots[k], false, tau, &maps);
    AppendPlaneMap(knots[k], true, tau, &inverse_maps);
  }
  const GLsizei n = static_cast<GLsizei>(knots.size());
  SetTimedUniforms(timed_plate, camera, span);
  glUniform4fv(timed_plate.maps, 3 * n, maps.data());
  glUniform1f(Uniform(timed_plate.id, "u_gray"), static_cast<float>(print.paper_gray) / 255.0f);
  glBindVertexArray(grid_vao);
  glDrawArrays(GL_TRIANGLES, 0, grid_count);
  if (!print.discs.empty()) {
    UpdateTimedQuads(camera);
    SetTimedUniforms(timed_disc, camera, span);
    glUniform4fv(timed_disc.maps, 3 * n, inverse_maps.data());
    glUniform2f(timed_disc.half, static_cast<float>(0.5 * print.plate_width_m),
                static_cast<float>(0.5 * print.plate_height_m));
    glUniform1f(timed_disc.depth, static_cast<float>(print.paper_gray - print.ink_gray) / 255.0f);
    glUniform1f(timed_disc.piece_px, static_cast<float>(piece_px));
    FillVertexArray(&quad_vao, &quad_vbo, quad_vertices, GL_STREAM_DRAW, 2);
    glBindVertexArray(quad_vao);
    glEnable(GL_BLEND);
    glBlendEquation(GL_FUNC_REVERSE_SUBTRACT);
    glBlendFunc(GL_ONE, GL_ONE);
    glDrawArrays(GL_TRIANGLES, 0, static_cast<GLsizei>(6 * print.discs.size()));
    glDisable(GL_BLEND);
  }
  FinishFrame(camera, out);
}

void Renderer::SetFormation(const ImageFormation& formation) {
  const std::string problem = formation.Validate();
  if (!problem.empty()) throw InputError("image formation: " + problem);
  ImageFormation reseeded = impl_->options.formation;
  reseeded.seed = formation.seed;
  impl_->options.formation = formation;
  if (formation == reseeded) {
    impl_->rng.seed(formation.seed);  // only the seed changed: keep the pass and its tables
  } else {
    impl_->ApplyFormation();
  }
}

const RendererOptions& Renderer::options() const { return impl_->options; }
const GlInfo& Renderer::info() const { return impl_->info; }

}  // namespace pulsevs::renderer
