#pragma once
// How the renderer forms the image from the rendered irradiance (renderer/renderer.h):
// MSAA, defocus blur, exposure and contrast, additive noise, 8-bit rounding. Plain options,
// no renderer needed to hold, compare or check them.
#include <cstdint>
#include <string>

#include "core/settings.h"

namespace pulsevs::renderer {

// How the image is formed from the rendered irradiance, in this order: MSAA (while drawing),
// defocus blur, exposure and contrast, additive noise, clamping and 8-bit rounding.
struct ImageFormation {
  double blur_sigma_px = 0.0;  // Gaussian defocus blur σ (px); 0 = off, at most 20
  double exposure = 1.0;       // gain on the gray level: g' = exposure · g
  double contrast = 1.0;       // about mid-gray: g'' = 127.5 + contrast · (g' − 127.5)
  double noise_sigma = 0.0;    // additive Gaussian noise σ in gray levels; 0 = off
  int msaa_samples = 0;        // 0 or 1 = off; else 2, 4, 8 (clamped to the driver's maximum)
  std::uint64_t seed = 1;      // seeds the noise (one std::mt19937_64 draw per frame; the
                               // noise of each pixel is a hash of that draw and its index)

  bool PostProcess() const {
    return blur_sigma_px > 0.0 || exposure != 1.0 || contrast != 1.0 || noise_sigma > 0.0;
  }
  // "" or "<key>: <what was expected>" (the definitions below).
  std::string Validate() const;

  // The image-formation keys of a scenario's `vision:` section (core/settings.h).
  template <class Archive>
  void Serialize(Archive* a) {
    using settings::Setting;
    a->Visit(Setting("noise_sigma", &noise_sigma)
                 .Min(0)
                 .Max(255)
                 .Unit("gray levels")
                 .Doc("additive Gaussian pixel noise σ; 0 = off"));
    a->Visit(Setting("blur_sigma_px", &blur_sigma_px)
                 .Min(0)
                 .Max(20)
                 .Unit("px")
                 .Doc("Gaussian defocus blur σ; 0 = off"));
    a->Visit(Setting("exposure", &exposure)
                 .Above(0)
                 .Max(100)
                 .Doc("brightness gain on the gray level: g' = exposure · g"));
    a->Visit(Setting("contrast", &contrast)
                 .Min(0)
                 .Max(100)
                 .Doc("contrast about mid-gray: g'' = 127.5 + contrast · (g' − 127.5)"));
    a->Visit(Setting("msaa", &msaa_samples)
                 .Rule(&MsaaProblem)
                 .Unit("samples")
                 .Doc("multisample anti-aliasing: 0 or 1 = off, else 2, 4 or 8"));
  }
  static std::string MsaaProblem(const int& samples);
  bool operator==(const ImageFormation&) const = default;
};

}  // namespace pulsevs::renderer
