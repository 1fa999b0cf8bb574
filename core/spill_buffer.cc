#include "core/spill_buffer.h"

#include <algorithm>
#include <cstring>
#include <stdexcept>

namespace pulsevs {

SpillBuffer::~SpillBuffer() {
  if (spill_ != nullptr) std::fclose(spill_);
}

void SpillBuffer::Append(const void* data, std::size_t n) {
  const char* bytes = static_cast<const char*>(data);
  const std::size_t in_memory = std::min(n, memory_bytes_ - std::min(memory_bytes_, head_.size()));
  head_.append(bytes, in_memory);
  size_ += n;
  if (in_memory == n) return;
  if (spill_ == nullptr) {
    spill_ = std::tmpfile();
    if (spill_ == nullptr) throw std::runtime_error("cannot create a temporary file");
  }
  if (reading_spill_) StopReadingSpill();
  if (std::fwrite(bytes + in_memory, 1, n - in_memory, spill_) != n - in_memory) {
    throw std::runtime_error("cannot write a temporary file");
  }
}

void SpillBuffer::Rewind() {
  read_ = 0;
  if (reading_spill_) StopReadingSpill();
}

bool SpillBuffer::Read(void* out, std::size_t n) {
  if (read_ + n > size_) return false;
  char* dst = static_cast<char*>(out);
  if (read_ < head_.size()) {
    const std::size_t k = std::min(n, head_.size() - read_);
    std::memcpy(dst, head_.data() + read_, k);
    read_ += k;
    dst += k;
    n -= k;
  }
  if (n == 0) return true;
  if (!reading_spill_) StartReadingSpill();
  if (std::fread(dst, 1, n, spill_) != n) return false;
  read_ += n;
  return true;
}

void SpillBuffer::StartReadingSpill() {
  std::fflush(spill_);
  std::rewind(spill_);
  reading_spill_ = true;
}

void SpillBuffer::StopReadingSpill() {
  std::fseek(spill_, 0, SEEK_END);
  reading_spill_ = false;
}

}  // namespace pulsevs
