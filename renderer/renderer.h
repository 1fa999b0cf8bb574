#pragma once
// Headless off-screen renderer of a planar target: pose -> 8-bit gray image.
//
// One EGL context (surfaceless or device platform, no display, no window) is created when
// the Renderer is constructed and kept; Render() is the per-frame path: it draws the target
// into a framebuffer object of the camera's size and reads it back into a caller-owned
// Image8 whose storage is reused between frames. The print is either a texture (sampled
// with trilinear mipmaps) or a DiscPrint, shaded analytically: each pixel gets the exact
// area coverage of the disc edge over its square footprint (no texture, no mip pyramid,
// no level-of-detail blur).
// The projection matches OpenCV's pixel convention exactly (renderer/projection.h).
//
// Image formation (all off by default, all seeded): MSAA (in GL), then on the read-back
// frame (CPU, float): defocus blur, brightness and contrast, additive Gaussian noise, and
// 8-bit quantisation, which always applies.
//
// No GL or EGL types appear here (pimpl). A Renderer and its context belong to the thread
// that uses it; use one Renderer per worker thread.
#include <Eigen/Core>
#include <cstdint>
#include <functional>
#include <memory>
#include <mutex>
#include <optional>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

#include "core/camera.h"
#include "core/enum_names.h"
#include "core/image.h"
#include "core/pose.h"
#include "core/settings.h"
#include "core/target.h"
#include "renderer/image_formation.h"

namespace pulsevs::renderer {

// Raised when no EGL display or GL context can be had (a system problem, not bad input).
// The message names the EGL/GL call that failed and what to install.
class RendererError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

enum class EglPlatform {
  kAuto,         // a hardware EGL device if there is one, else Mesa surfaceless, else any device
  kSurfaceless,  // EGL_MESA_platform_surfaceless
  kDevice,       // EGL_EXT_platform_device (the usual path on NVIDIA)
};
constexpr auto EnumNames(EglPlatform) {
  return std::to_array<EnumName<EglPlatform>>({{EglPlatform::kAuto, "auto"},
                                               {EglPlatform::kSurfaceless, "surfaceless"},
                                               {EglPlatform::kDevice, "device"}});
}

// True once a Renderer has initialised an EGL display in this process (displays stay
// initialised when their renderers are gone, until ReleaseIdleDisplays). A process that
// forks children which render must fork with no display initialised: a driver's state does
// not survive fork() (Mesa's llvmpipe threads are not in the child, which hangs on them).
bool AnyDisplayInitialized();

// Terminates every initialised display that no live Renderer uses (Mesa's driver threads
// end with it; its library stays loaded); the next Renderer initialises one again. First
// calls every release registered by RegisterIdleRelease. Returns !AnyDisplayInitialized():
// false while a Renderer is alive.
bool ReleaseIdleDisplays();

// While the returned lock is held, no Renderer of this process starts a display (one being
// made waits for it). A worker pool takes it, calls ReleaseIdleDisplays and forks under it,
// so that no display can start between the two (a child would inherit a driver's half-made
// state and hang); it unlocks it in the parent and in each child after fork().
std::unique_lock<std::mutex> HoldDisplayStarts();

// Registers how a keeper of renderers between uses (a process-wide cache of a vision loop)
// destroys those it is not using at the moment, for ReleaseIdleDisplays (called without the
// renderer's lock held, in the thread that calls ReleaseIdleDisplays). Never unregistered.
void RegisterIdleRelease(std::function<void()> release);

struct RendererOptions {
  EglPlatform platform = EglPlatform::kAuto;
  int device_index = -1;  // device platform: which EGL device (-1 = first that works)
  double near_m = 0.01;   // clipping planes along the optical axis, metres
  double far_m = 100.0;
  int background_gray = 0;  // gray level outside the target mesh, 0..255
  // Texture sampling. The default samples one mip level coarser than the pixel footprint:
  // edges come out band-limited (about 2 px wide) instead of aliased, which keeps edge- and
  // corner-based detectors (cornerSubPix) unbiased to ~0.01 px at no cost; 0 is sharper
  // (GL's default), with phase-dependent corner errors up to ~0.1 px.
  double lod_bias = 1.0;  // level-of-detail bias, mip levels (−4..4)
  ImageFormation formation;
  std::string Validate() const;
};

// A print of dark discs on a uniform plate, drawn without a texture. Gray of a pixel:
//   g = paper − (paper − ink) · c,  c = ∫ over the pixel's square of 1[inside a disc],
// evaluated at each pixel from the exact pixel-to-plate homography H⁻¹ (pixel centre and
// its Jacobian), with the disc edge taken as straight across the pixel less its mean
// curvature offset 1/(24 r) (r the radius in pixels): the ink is the ellipse's area to
// within 0.5 % down to r = 2 px. Discs must not overlap and lie on the plate.
struct DiscPrint {
  struct Disc {
    Eigen::Vector2d centre_T = Eigen::Vector2d::Zero();  // in the plane z = 0 of T, m
    double radius_m = 0.0;
  };
  std::vector<Disc> discs;
  int ink_gray = 0, paper_gray = 255;
  // The plate, centred on T's origin: coverage is cut at its edges.
  double plate_width_m = 0.0, plate_height_m = 0.0;
  // The discs of a target's features and markers, its plate. Throws InputError if a mark
  // is not a disc (a checkerboard corner).
  static DiscPrint Of(const PlanarTarget& target, int ink_gray = 0, int paper_gray = 255);
  // Empty when valid, else what is wrong (positive finite radii, discs on the plate and
  // apart, grays in 0..255 with ink darker than paper).
  std::string Validate() const;
};

struct GlInfo {
  std::string platform;  // "surfaceless" or "device"
  std::string egl_vendor, egl_version;
  std::string gl_vendor, gl_renderer, gl_version;
  int max_renderbuffer_size = 0;  // GL_MAX_RENDERBUFFER_SIZE: the largest image side
};

class Renderer {
 public:
  // Creates the EGL display and GL context. Throws InputError on invalid options and
  // RendererError when no EGL display or context can be had.
  explicit Renderer(const RendererOptions& options = {});
  ~Renderer();
  Renderer(const Renderer&) = delete;
  Renderer& operator=(const Renderer&) = delete;

  // Makes this renderer's GL context no longer current on the calling thread, so that
  // another thread may use the renderer next (an EGL context is current on one thread at a
  // time, and stays so until released: a thread that ended holding it would lock it out for
  // good). Every call that draws makes it current again. Cheap; harmless when not current.
  void ReleaseFromThread();

  // Loads the target mesh (Wavefront OBJ text, parsed by assimp; positions in the target
  // frame T, metres, with texture coordinates) and its texture (8-bit gray, rows top first).
  // The caller reads the files, once (io::LoadTarget keeps both in its TargetAsset);
  // `mesh_name` and `texture_name` name them in messages. Throws InputError for a malformed
  // mesh or a bad texture. `lod_bias`, when given, replaces RendererOptions::lod_bias for
  // this target: the right band-limit depends on the print (discs want less texture blur
  // than checker corners).
  void LoadTarget(std::string_view mesh_obj, const Image8& texture,
                  std::optional<double> lod_bias = std::nullopt,
                  const std::string& mesh_name = "mesh",
                  const std::string& texture_name = "texture");

  // Loads the target mesh (as above; texture coordinates unused) with an analytic disc
  // print instead of a texture. Throws InputError for a malformed mesh or an invalid print
  // (`print_name` names it).
  void LoadTarget(std::string_view mesh_obj, const DiscPrint& print,
                  const std::string& mesh_name = "mesh", const std::string& print_name = "print");

  // Renders the target seen from the camera at X_CT (pose of T in the camera frame C) into
  // *out (gray, camera.width × camera.height, rows top first): a camera at rest over the
  // whole exposure. Storage is reused when the size does not change. Throws InputError for
  // an invalid camera, a lens or a moving exposure asked of a textured print, or if no
  // target was loaded.
  void Render(const Pose& X_CT, const PinholeCamera& camera, Image8* out);

  // The pose of T in C at time t (s): the camera's true motion over one exposure.
  using PoseAtTime = std::function<Pose(double t)>;
  // Renders the image whose exposure ends at t_end (the last row's end under a rolling
  // shutter; ImageFormation::Span gives how long before t_end the first row starts). The
  // disc print is integrated over each row's window along the motion, analytically: the
  // window is cut into pieces at knots: K equal pieces (K from the image motion: at most
  // half a pixel of feature motion each) and every instant of `breaks` inside the window
  // (where the motion's velocity may jump: a pulse edge; at most kMaxKnots knots), each pixel's
  // plate point moves linearly in time within a piece, and the coverage of the disc edge
  // (the static print's edge model) is integrated exactly over that linear motion. The
  // plate's outline is drawn at each row's mid-exposure pose (sheared and bent, not
  // smeared). Lens distortion (camera.distortion_model) is inverted per pixel by Newton's
  // method to round-off. With no exposure, no rolling readout and no lens the image is the
  // static one of X_CT_at(t_end), bit for bit.
  void RenderExposure(const PoseAtTime& X_CT_at, double t_end, const PinholeCamera& camera,
                      Image8* out, const std::vector<double>& breaks = {});
  static constexpr int kMaxKnots = 65;

  // Replaces the image formation options (and reseeds the noise). Throws InputError.
  void SetFormation(const ImageFormation& formation);
  const RendererOptions& options() const;
  const GlInfo& info() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace pulsevs::renderer
