#pragma once
// Helper programs (the plot scripts) run without a shell: the argument vector goes to
// posix_spawn as it is, so no path or name can be read as a command.
#include <string>
#include <vector>

namespace pulsevs::io {

struct ProgramResult {
  int exit_status = -1;          // the program's exit status; -1 if it did not exit normally
  int signal = 0;                // the signal that ended it, if any
  std::string Describe() const;  // "exit status 3", "killed by signal 9"
};

// Runs argv[0] (a path, not searched in PATH) with the arguments argv[1..], standard
// output going to the caller's stderr (the caller's stdout stays machine-readable), and
// waits for it. Throws InputError if it cannot be started.
ProgramResult RunProgram(const std::vector<std::string>& argv);

}  // namespace pulsevs::io
