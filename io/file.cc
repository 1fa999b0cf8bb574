#include "io/file.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <filesystem>

#include "core/error.h"

namespace pulsevs::io {
namespace {

const char* KindOf(mode_t m) {
  if (S_ISREG(m)) return "regular file";
  if (S_ISDIR(m)) return "directory";
  if (S_ISFIFO(m)) return "FIFO";
  if (S_ISCHR(m)) return "character device";
  if (S_ISBLK(m)) return "block device";
  if (S_ISSOCK(m)) return "socket";
  return "special file";
}

std::string Errno(const std::string& path, const char* what) {
  return path + ": " + what + " (" + std::strerror(errno) + ")";
}

// Closes the descriptor on every path out.
struct Fd {
  int fd;
  ~Fd() {
    if (fd >= 0) ::close(fd);
  }
};

}  // namespace

std::string FileKind(const std::string& path) {
  struct stat st;
  if (::stat(path.c_str(), &st) != 0) return "missing";
  return KindOf(st.st_mode);
}

std::string ReadRegularFile(const std::string& path, std::size_t max_bytes) {
  if (path.empty()) throw InputError("expected a file path, got ''");
  // O_NONBLOCK: opening a FIFO for reading must not wait for a writer.
  Fd f{::open(path.c_str(), O_RDONLY | O_NONBLOCK | O_NOCTTY | O_CLOEXEC)};
  if (f.fd < 0) {
    if (errno == ENOENT) throw InputError(path + ": cannot read: no such file");
    throw InputError(Errno(path, "cannot open for reading"));
  }
  struct stat st;
  if (::fstat(f.fd, &st) != 0) throw InputError(Errno(path, "cannot stat"));
  if (!S_ISREG(st.st_mode)) {
    throw InputError(path + ": is a " + KindOf(st.st_mode) + ", expected a regular file");
  }
  const auto size = static_cast<std::size_t>(st.st_size);
  if (size > max_bytes) {
    throw InputError(path + ": " + std::to_string(size) + " bytes, more than the " +
                     std::to_string(max_bytes) + " an input file may have");
  }
  std::string out(size, '\0');
  std::size_t done = 0;
  while (done < size) {
    const ssize_t n = ::read(f.fd, out.data() + done, size - done);
    if (n < 0 && errno == EINTR) continue;
    if (n < 0) throw InputError(Errno(path, "read failed"));
    if (n == 0) break;  // shrank while reading
    done += static_cast<std::size_t>(n);
  }
  out.resize(done);
  return out;
}

void WriteFileAtomic(const std::string& path, const std::string& contents) {
  namespace fs = std::filesystem;
  if (path.empty()) throw InputError("expected an output file path, got ''");
  const std::string kind = FileKind(path);
  if (kind != "missing" && kind != "regular file") {
    throw InputError(path + ": is a " + kind +
                     ", expected a regular file or a new path (outputs replace only files)");
  }
  const fs::path target(path);
  std::string name = ".";  // built with += (GCC 12 warns falsely on a "." + chain here)
  name += target.filename().string();
  name += ".tmp";
  name += std::to_string(::getpid());
  const fs::path tmp = target.parent_path() / name;
  Fd f{::open(tmp.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC | O_NOFOLLOW, 0644)};
  if (f.fd < 0) throw InputError(Errno(path, "cannot create a file beside it"));
  std::size_t done = 0;
  while (done < contents.size()) {
    const ssize_t n = ::write(f.fd, contents.data() + done, contents.size() - done);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) {
      const std::string why = Errno(path, "write failed");
      ::unlink(tmp.c_str());
      throw InputError(why);
    }
    done += static_cast<std::size_t>(n);
  }
  if (::close(f.fd) != 0) {
    f.fd = -1;
    const std::string why = Errno(path, "write failed");
    ::unlink(tmp.c_str());
    throw InputError(why);
  }
  f.fd = -1;
  if (::rename(tmp.c_str(), path.c_str()) != 0) {
    const std::string why = Errno(path, "cannot move the written file into place");
    ::unlink(tmp.c_str());
    throw InputError(why);
  }
}

}  // namespace pulsevs::io
