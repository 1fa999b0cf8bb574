#pragma once
// PNG files for the CLI and tools (libpng): 8-bit gray or RGB images, written atomically.
#include <cstdint>
#include <memory>
#include <string>

#include "core/image.h"

namespace pulsevs::io {

// The largest image read: 16384 pixels on a side, 2^26 pixels (64 MiB gray) in all. The
// header is checked before decoding, so a PNG that claims more is refused unread.
inline constexpr unsigned kMaxPngSide = 16384;
inline constexpr std::uint64_t kMaxPngPixels = std::uint64_t{1} << 26;

// Encodes an 8-bit gray (channels 1) or RGB (channels 3) image as PNG bytes.
std::string EncodePng(const Image8& image);
// Writes `image` to `path` atomically (io::WriteFileAtomic). Throws InputError on failure.
void WritePng(const std::string& path, const Image8& image);
// Reads a PNG as 8-bit gray (colour is converted). Throws InputError naming the file.
Image8 ReadPngGray(const std::string& path);
// The same from the file's bytes (read once by the caller); `name` names it in messages.
Image8 DecodePngGray(const std::string& bytes, const std::string& name);
// Reads a PNG as it is stored: gray (channels 1) or RGB (channels 3; an alpha channel is
// composed over black). Throws InputError naming the file.
Image8 ReadPng(const std::string& path);

// Encodes and writes PNGs (atomically, as WritePng) on one worker thread, in the order
// submitted, so that compression, most of an image dump's cost, leaves the caller's path.
// The thread starts with the first Submit (none for a writer never used). Submit blocks
// while `max_pending` images wait, which bounds the memory. Flush() waits for every image
// and rethrows the first failure (the InputError of WritePng, naming the file); later
// images are still written. The destructor waits as well but cannot report: call Flush.
class BackgroundPngWriter {
 public:
  explicit BackgroundPngWriter(int max_pending = 4);
  ~BackgroundPngWriter();
  BackgroundPngWriter(const BackgroundPngWriter&) = delete;
  BackgroundPngWriter& operator=(const BackgroundPngWriter&) = delete;
  void Submit(std::string path, Image8 image);
  void Flush();

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

struct PngSize {
  int width = 0, height = 0;
};
// Reads only the header. Throws InputError for a missing or non-PNG file.
PngSize ReadPngSize(const std::string& path);
PngSize PngSizeOf(const std::string& bytes, const std::string& name);

}  // namespace pulsevs::io
