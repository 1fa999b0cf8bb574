#pragma once
// Bytes written once and read back in order: the first `memory_bytes` in memory, the rest in
// an anonymous temporary file (deleted when closed), so that a log or an output of any length
// costs bounded memory. The one spill-to-file buffer of the project: control::CentreLog (the
// ripple reference's centres) and io::NumericTable (a CSV file's rows as numbers) are views of it.
#include <cstddef>
#include <cstdio>
#include <string>

namespace pulsevs {

class SpillBuffer {
 public:
  explicit SpillBuffer(std::size_t memory_bytes) : memory_bytes_(memory_bytes) {}
  ~SpillBuffer();
  SpillBuffer(const SpillBuffer&) = delete;
  SpillBuffer& operator=(const SpillBuffer&) = delete;

  // Throws std::runtime_error when the temporary file cannot be created or written.
  void Append(const void* data, std::size_t n);
  std::size_t size() const { return size_; }

  // Sequential reads: Rewind() to the first byte; Read() fills `n` bytes, false past the end.
  void Rewind();
  bool Read(void* out, std::size_t n);

  // Calls chunk(data, n) over every byte appended so far, in order; the buffer stays as it
  // is (appending may go on).
  template <class Chunk>
  void ForEach(Chunk&& chunk) {
    if (!head_.empty()) chunk(head_.data(), head_.size());
    if (spill_ == nullptr) return;
    StartReadingSpill();
    char block[1 << 16];
    std::size_t n = 0;
    while ((n = std::fread(block, 1, sizeof block, spill_)) > 0) chunk(block, n);
    StopReadingSpill();
  }

 private:
  void StartReadingSpill();
  void StopReadingSpill();

  std::size_t memory_bytes_;
  std::string head_;            // the first memory_bytes_ bytes
  std::FILE* spill_ = nullptr;  // the rest
  std::size_t size_ = 0, read_ = 0;
  bool reading_spill_ = false;
};

}  // namespace pulsevs
