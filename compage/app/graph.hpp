#pragma once
// `compage graph`: a validated system drawn as Graphviz DOT (instances as nodes in clusters by
// host and process, topics as edges from each writer to each reader), and the SVG of it made
// by Debian's `dot`. See docs/placement.md, "Drawing a system: compage graph".

#include <filesystem>
#include <string>

#include "compage/config.hpp"
#include "compage/error.hpp"

namespace compage::cli {

/// @brief What graph_dot() draws.
struct GraphOptions {
  /// Only the instances placed on this host (as `compage run --host NAME` starts them); the
  /// ends of their topics on other hosts become small topic nodes. Empty: the whole system.
  std::string only_host;
};

/// @brief A double-quoted DOT string of `text`: `"` and `\` escaped, line breaks as `\n`.
std::string dot_quoted(std::string_view text);

/// @brief The DOT text of `config`. Deterministic: the same configuration gives the same bytes.
std::string graph_dot(const SystemConfig& config, const GraphOptions& options = {});

/// @brief `dot` (Graphviz) could not be started: not installed, or not on PATH.
class DotNotFound : public Error {
 public:
  using Error::Error;
};

/// @brief Runs `dot -Tsvg -o svg` (fork + execvp, no shell) with `dot_text` on its standard input.
/// @throws DotNotFound when `dot` cannot be executed; std::runtime_error when it fails.
void render_svg(const std::string& dot_text, const std::filesystem::path& svg);

}  // namespace compage::cli
