// What the file-reading fuzz targets share: a scratch folder of their own
// (in memory where /dev/shm exists) and the input written to a file in it.
#pragma once

#include <unistd.h>

#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <string>

#include <boost/filesystem.hpp>

namespace aie::fuzz {

// One folder per process, made on first use and kept for the process's life.
inline const boost::filesystem::path& scratch() {
  static const boost::filesystem::path dir = [] {
    const char* shm = "/dev/shm";
    const boost::filesystem::path base =
        boost::filesystem::is_directory(shm) ? boost::filesystem::path(shm) : boost::filesystem::temp_directory_path();
    const auto d = base / ("aie-fuzz-" + std::to_string(::getpid()));
    boost::filesystem::create_directories(d);
    return d;
  }();
  return dir;
}

// Writes the input, as it is, to `path` (aborts when it cannot: the harness
// would test nothing).
inline void write_input(const boost::filesystem::path& path, const uint8_t* data, size_t size) {
  boost::filesystem::create_directories(path.parent_path());
  std::FILE* f = std::fopen(path.string().c_str(), "wb");
  if (!f) std::abort();
  if (size > 0 && std::fwrite(data, 1, size, f) != size) std::abort();
  if (std::fclose(f) != 0) std::abort();
}

}  // namespace aie::fuzz
