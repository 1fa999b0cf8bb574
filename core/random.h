#pragma once
// Seed mixing shared by the modules.
#include <cstdint>

namespace pulsevs {

// The golden-ratio increment of SplitMix64, ⌊2⁶⁴/φ⌋.
inline constexpr std::uint64_t kGoldenGamma = 0x9e3779b97f4a7c15ULL;

// SplitMix64 (Steele, Lea & Flood 2014): one step of the generator whose state is x, i.e.
// the mix of x + kGoldenGamma. Consecutive or evenly spaced inputs give decorrelated
// outputs: sub-seeds from one user seed, per-pixel noise streams indexed by position.
constexpr std::uint64_t SplitMix64(std::uint64_t x) {
  x += kGoldenGamma;
  x = (x ^ (x >> 30)) * 0xbf58476d1ce4e5b9ULL;
  x = (x ^ (x >> 27)) * 0x94d049bb133111ebULL;
  return x ^ (x >> 31);
}

}  // namespace pulsevs
