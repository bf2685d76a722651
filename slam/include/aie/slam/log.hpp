// The SLAM core's diagnostics: one process-wide level and sink that the host
// sets (aie --log-level). Callers test enabled() before they format a line, so
// a disabled level costs one atomic load.
#pragma once

#include <functional>
#include <optional>
#include <string>

namespace aie::slam::log {

enum class Level { trace, debug, info, warn, error, off };

// "trace", "debug", ...; parse_level("bogus") is empty.
const char* to_string(Level level);
std::optional<Level> parse_level(const std::string& name);

// Lines below `level` are dropped; Level::off drops every line. The default
// is warn, or debug while the deprecated AIE_SLAM_DEBUG variable is set.
void set_level(Level level);
Level level();
bool enabled(Level level);

// Receives every line that passes the level, without a trailing newline. Calls
// are serialised (tracking and local mapping both write), so a sink needs no
// lock of its own but must not write to this log itself. An empty sink
// restores the default: stderr, each line prefixed "[slam <level>] ".
using Sink = std::function<void(Level, const std::string&)>;
void set_sink(Sink sink);

void write(Level level, const std::string& line);
// printf-style; the arguments are formatted only when the level is enabled.
void writef(Level level, const char* format, ...) __attribute__((format(printf, 2, 3)));

}  // namespace aie::slam::log
