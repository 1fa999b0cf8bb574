#include "io/png_io.h"

#include <png.h>

#include <algorithm>
#include <condition_variable>
#include <csetjmp>
#include <cstdint>
#include <deque>
#include <exception>
#include <mutex>
#include <thread>
#include <utility>

#include "core/error.h"
#include "io/file.h"

namespace pulsevs::io {
namespace {

// png_image reader over `bytes` (which must outlive it), positioned after the header, whose
// size is checked before anything is decoded; throws with the file name on failure.
void BeginRead(const std::string& path, const std::string& bytes, png_image* image) {
  *image = png_image{};
  image->version = PNG_IMAGE_VERSION;
  if (!png_image_begin_read_from_memory(image, bytes.data(), bytes.size())) {
    const std::string why = image->message;
    png_image_free(image);
    throw InputError(path + ": cannot read as PNG (" + why + ")");
  }
  if (image->width == 0 || image->height == 0 || image->width > kMaxPngSide ||
      image->height > kMaxPngSide || std::uint64_t{image->width} * image->height > kMaxPngPixels) {
    const std::string size = std::to_string(image->width) + "x" + std::to_string(image->height);
    png_image_free(image);
    throw InputError(path + ": PNG of " + size + " pixels, expected 1 to " +
                     std::to_string(kMaxPngSide) + " on a side and at most " +
                     std::to_string(kMaxPngPixels) + " pixels");
  }
}

}  // namespace

namespace {

void AppendToString(png_structp png, png_bytep data, png_size_t size) {
  static_cast<std::string*>(png_get_io_ptr(png))->append(reinterpret_cast<const char*>(data), size);
}

// libpng reports errors by longjmp: nothing with a destructor lives between the setjmp and
// the calls that may jump (the rows are pointers into `image`, `out` is the caller's).
bool EncodeInto(const Image8& image, std::string* out, const char** error) {
  png_structp png = png_create_write_struct(PNG_LIBPNG_VER_STRING, nullptr, nullptr, nullptr);
  if (png == nullptr) {
    *error = "png_create_write_struct failed";
    return false;
  }
  png_infop info = png_create_info_struct(png);
  if (info == nullptr || setjmp(png_jmpbuf(png))) {
    png_destroy_write_struct(&png, &info);
    *error = "libpng failed";
    return false;
  }
  png_set_write_fn(png, out, AppendToString, nullptr);
  png_set_IHDR(png, info, static_cast<png_uint_32>(image.width),
               static_cast<png_uint_32>(image.height), 8,
               image.channels == 1 ? PNG_COLOR_TYPE_GRAY : PNG_COLOR_TYPE_RGB, PNG_INTERLACE_NONE,
               PNG_COMPRESSION_TYPE_BASE, PNG_FILTER_TYPE_BASE);
  png_set_filter(png, PNG_FILTER_TYPE_BASE, PNG_FILTER_NONE);
  png_set_compression_level(png, 1);
  png_write_info(png, info);
  for (int y = 0; y < image.height; ++y) {
    png_write_row(png, const_cast<png_bytep>(image.row(y)));
  }
  png_write_end(png, nullptr);
  png_destroy_write_struct(&png, &info);
  return true;
}

}  // namespace

// Speed over size: zlib level 1 and no row filters, about 5 times faster than libpng's
// defaults (filter search, level 6) on noisy camera images, for files ~25 % larger; the
// pixels are the same. Image dumps are outputs of the loop, so their cost is the loop's.
std::string EncodePng(const Image8& image) {
  if (image.width <= 0 || image.height <= 0 || (image.channels != 1 && image.channels != 3) ||
      image.data.size() != static_cast<size_t>(image.width) * image.height * image.channels) {
    throw InputError("cannot encode PNG: expected a non-empty gray or RGB image");
  }
  std::string out;
  out.reserve(image.data.size() / 2 + 1024);
  const char* error = nullptr;
  if (!EncodeInto(image, &out, &error))
    throw InputError(std::string("cannot encode PNG: ") + error);
  return out;
}

void WritePng(const std::string& path, const Image8& image) {
  WriteFileAtomic(path, EncodePng(image));
}

struct BackgroundPngWriter::Impl {
  int max_pending = 4;
  std::mutex mutex;
  std::condition_variable changed;
  std::deque<std::pair<std::string, Image8>> queue;
  bool busy = false, stop = false;
  std::exception_ptr failure;
  std::thread worker;

  void Run() {
    std::unique_lock<std::mutex> lock(mutex);
    for (;;) {
      changed.wait(lock, [&] { return stop || !queue.empty(); });
      if (queue.empty()) return;  // stop, and nothing left
      auto [path, image] = std::move(queue.front());
      queue.pop_front();
      busy = true;
      changed.notify_all();  // room for a waiting Submit
      lock.unlock();
      std::exception_ptr e;
      try {
        WritePng(path, image);
      } catch (...) {
        e = std::current_exception();
      }
      lock.lock();
      busy = false;
      if (e && !failure) failure = e;
      changed.notify_all();
    }
  }
};

BackgroundPngWriter::BackgroundPngWriter(int max_pending) : impl_(std::make_unique<Impl>()) {
  impl_->max_pending = std::max(1, max_pending);
}

BackgroundPngWriter::~BackgroundPngWriter() {
  if (!impl_->worker.joinable()) return;
  {
    std::lock_guard<std::mutex> lock(impl_->mutex);
    impl_->stop = true;
  }
  impl_->changed.notify_all();
  impl_->worker.join();
}

void BackgroundPngWriter::Submit(std::string path, Image8 image) {
  Impl& m = *impl_;
  std::unique_lock<std::mutex> lock(m.mutex);
  if (!m.worker.joinable()) m.worker = std::thread([&m] { m.Run(); });
  m.changed.wait(lock, [&] { return static_cast<int>(m.queue.size()) < m.max_pending; });
  m.queue.emplace_back(std::move(path), std::move(image));
  m.changed.notify_all();
}

void BackgroundPngWriter::Flush() {
  Impl& m = *impl_;
  std::unique_lock<std::mutex> lock(m.mutex);
  m.changed.wait(lock, [&] { return m.queue.empty() && !m.busy; });
  if (m.failure) std::rethrow_exception(std::exchange(m.failure, nullptr));
}

Image8 ReadPngGray(const std::string& path) { return DecodePngGray(ReadRegularFile(path), path); }

namespace {

// The image in `bytes` as gray (channels 1) or RGB (channels 3, colour kept).
Image8 Decode(const std::string& bytes, const std::string& path, int channels) {
  png_image p;
  BeginRead(path, bytes, &p);
  p.format = channels == 3 ? PNG_FORMAT_RGB : PNG_FORMAT_GRAY;
  Image8 img;
  img.Resize(static_cast<int>(p.width), static_cast<int>(p.height), channels);
  if (!png_image_finish_read(&p, nullptr, img.data.data(), 0, nullptr)) {
    const std::string why = p.message;
    png_image_free(&p);
    throw InputError(path + ": cannot decode PNG (" + why + ")");
  }
  return img;
}

}  // namespace

Image8 DecodePngGray(const std::string& bytes, const std::string& path) {
  return Decode(bytes, path, 1);
}

Image8 ReadPng(const std::string& path) {
  const std::string bytes = ReadRegularFile(path);
  png_image p;
  BeginRead(path, bytes, &p);
  const bool colour = (p.format & PNG_FORMAT_FLAG_COLOR) != 0;
  png_image_free(&p);
  return Decode(bytes, path, colour ? 3 : 1);
}

PngSize ReadPngSize(const std::string& path) { return PngSizeOf(ReadRegularFile(path), path); }

PngSize PngSizeOf(const std::string& bytes, const std::string& path) {
  png_image p;
  BeginRead(path, bytes, &p);
  PngSize s{static_cast<int>(p.width), static_cast<int>(p.height)};
  png_image_free(&p);
  return s;
}

}  // namespace pulsevs::io
