#pragma once
// Output files: whole contents written atomically, so a reader never sees half a file.
#include <string>

namespace pulsevs::io {

// Writes `contents` to `path` atomically (temporary file in the same folder, then rename).
// Throws InputError naming the path on failure.
void WriteFileAtomic(const std::string& path, const std::string& contents);

}  // namespace pulsevs::io
