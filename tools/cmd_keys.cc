// pulsevs keys: every scenario and study key with its type, default, range, unit and
// description, from the settings' definitions (studies/keys.h).
#include <cstdio>
#include <memory>
#include <string>

#include "core/error.h"
#include "studies/keys.h"
#include "tools/commands.h"

namespace pulsevs::tools {

void RegisterKeysCommand(CLI::App& app) {
  auto format = std::make_shared<std::string>("markdown");
  CLI::App* cmd = Subcommand(app, "keys");
  cmd->add_option("--format", *format, "markdown (docs/scenario-keys.md) or json")
      ->capture_default_str();
  cmd->callback([format] {
    if (*format != "markdown" && *format != "json") {
      throw InputError("--format: expected markdown or json, got '" + *format + "'");
    }
    const std::string text = *format == "json" ? studies::KeysJson() : studies::KeysMarkdown();
    std::fwrite(text.data(), 1, text.size(), stdout);
  });
}

}  // namespace pulsevs::tools
