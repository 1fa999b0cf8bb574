#pragma once
// Files in and out. Inputs are read whole, once, and only if they are regular files of a
// bounded size: a directory, FIFO, device or socket given as an input is refused at once
// (never blocks). Outputs are written atomically, so a reader never sees half a file, and
// only over what is ours: a path that exists must be a regular file.
#include <cstddef>
#include <cstdio>
#include <string>

namespace pulsevs::io {

// The largest input file read by default (scenarios, studies, cameras, targets, meshes,
// textures): 64 MiB.
inline constexpr std::size_t kMaxInputBytes = std::size_t{64} << 20;

// The contents of `path`. Throws InputError "PATH: <what it is or why not>" if it is
// missing, not a regular file, larger than max_bytes or unreadable.
std::string ReadRegularFile(const std::string& path, std::size_t max_bytes = kMaxInputBytes);

// "regular file", "directory", "FIFO", "character device", ... for messages; "missing" if
// nothing is there (symbolic links are followed).
std::string FileKind(const std::string& path);
// Why `path` cannot be read as an input, for messages: "no such file" or "is a FIFO, expected
// a regular file" (what is there named); "" for a regular file.
std::string NotARegularFile(const std::string& path);

// An output directory given as `--out PATH` to `command`: true if it exists (a writable
// directory), false if it is still to be created (no name longer than NAME_MAX, the nearest
// existing ancestor a writable directory). Throws InputError "COMMAND: --out PATH: ..." if
// something else is there (naming what), it cannot be written or created, or looked at:
// before any work, so that a bad --out fails first.
bool CheckOutputDir(const std::string& command, const std::string& path);

// Writes `contents` to `path` atomically (temporary file in the same folder, then rename).
// Refuses an empty path, a symbolic link and a path that exists but is not a regular file (a
// device given as an output is never replaced). Throws InputError naming the path and the
// reason.
void WriteFileAtomic(const std::string& path, const std::string& contents);

// The same, written piece by piece: the file appears at `path` whole at Commit(), or not at
// all (the temporary is removed if Commit() is never reached).
class AtomicFile {
 public:
  explicit AtomicFile(const std::string& path);  // the checks of WriteFileAtomic
  ~AtomicFile();
  AtomicFile(const AtomicFile&) = delete;
  AtomicFile& operator=(const AtomicFile&) = delete;
  void Write(const char* data, std::size_t size);
  void Write(const std::string& s) { Write(s.data(), s.size()); }
  void Commit();

 private:
  [[noreturn]] void Fail(const char* what);
  std::string path_, tmp_;
  int fd_ = -1;
};

}  // namespace pulsevs::io
