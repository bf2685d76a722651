#include "aie/slam/log.hpp"

#include <atomic>
#include <cstdarg>
#include <cstdio>
#include <cstdlib>
#include <vector>

#include "aie/slam/thread_annotations.hpp"

namespace aie::slam::log {

namespace {

std::atomic<Level>& current_level() {
  // Set before the first use, so that the deprecated variable still works
  // in programs that never call set_level().
  static std::atomic<Level> level{std::getenv("AIE_SLAM_DEBUG") ? Level::debug : Level::warn};
  return level;
}

struct SinkSlot {
  Mutex mutex;
  Sink sink AIE_GUARDED_BY(mutex);
};

SinkSlot& sink_slot() {
  static SinkSlot slot;
  return slot;
}

void write_to_stderr(Level level, const std::string& line) {
  std::fprintf(stderr, "[slam %s] %s\n", to_string(level), line.c_str());
}

}  // namespace

const char* to_string(Level level) {
  switch (level) {
    case Level::trace: return "trace";
    case Level::debug: return "debug";
    case Level::info: return "info";
    case Level::warn: return "warn";
    case Level::error: return "error";
    case Level::off: return "off";
  }
  return "unknown";
}

std::optional<Level> parse_level(const std::string& name) {
  for (Level l : {Level::trace, Level::debug, Level::info, Level::warn, Level::error, Level::off})
    if (name == to_string(l)) return l;
  return std::nullopt;
}

void set_level(Level level) { current_level().store(level, std::memory_order_relaxed); }

Level level() { return current_level().load(std::memory_order_relaxed); }

bool enabled(Level level) {
  const Level threshold = current_level().load(std::memory_order_relaxed);
  return level != Level::off && threshold != Level::off && level >= threshold;
}

void set_sink(Sink sink) {
  SinkSlot& slot = sink_slot();
  MutexLock lock(slot.mutex);
  slot.sink = std::move(sink);
}

void write(Level level, const std::string& line) {
  if (!enabled(level)) return;
  SinkSlot& slot = sink_slot();
  MutexLock lock(slot.mutex);
  if (slot.sink)
    slot.sink(level, line);
  else
    write_to_stderr(level, line);
}

void writef(Level level, const char* format, ...) {
  if (!enabled(level)) return;
  va_list args;
  va_start(args, format);
  va_list sizing;
  va_copy(sizing, args);
  const int length = std::vsnprintf(nullptr, 0, format, sizing);
  va_end(sizing);
  if (length < 0) {
    va_end(args);
    return;
  }
  std::vector<char> buffer(static_cast<size_t>(length) + 1);
  std::vsnprintf(buffer.data(), buffer.size(), format, args);
  va_end(args);
  write(level, std::string(buffer.data(), static_cast<size_t>(length)));
}

}  // namespace aie::slam::log
