#pragma once

#include <fstream>
#include <string>

#include <boost/filesystem.hpp>

#include "aie/host/plugin_library.hpp"

namespace aie::test {

inline std::string fixture(const std::string& name) { return std::string(AIE_FIXTURE_DIR) + "/" + name; }

// What the host's loader says when it refuses `path`; "" when it loads.
inline std::string load_error(const std::string& path) {
  try {
    aie::host::PluginLibrary::load(path);
  } catch (const aie::host::PluginError& e) {
    return e.what();
  }
  return "";
}

// A fresh empty directory under the system temp dir, removed at scope exit.
struct TempDir {
  boost::filesystem::path path;
  TempDir() {
    path = boost::filesystem::temp_directory_path() / boost::filesystem::unique_path("aie-test-%%%%-%%%%");
    boost::filesystem::create_directories(path);
  }
  ~TempDir() {
    boost::system::error_code ec;
    boost::filesystem::remove_all(path, ec);
  }
  std::string file(const std::string& name) const { return (path / name).string(); }
  std::string write(const std::string& name, const std::string& text) const {
    std::ofstream(file(name)) << text;
    return file(name);
  }
};

}  // namespace aie::test
