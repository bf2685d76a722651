// Map files: a System's whole atlas saved after a run and loaded into the
// next (`aie run --save-map / --load-map`). A file is a 32-byte header
// (magic "AIEATLAS", format version, payload size, FNV-1a 64 checksum of the
// payload) and a Protobuf payload (proto/map_file.proto); the layout and
// why: slam/io/README.md.
#pragma once

#include <cstdint>
#include <stdexcept>
#include <string>

#include "aie/slam/atlas_snapshot.hpp"
#include "aie/slam/system.hpp"

namespace aie::slam::io {

inline constexpr char kMapFileMagic[8] = {'A', 'I', 'E', 'A', 'T', 'L', 'A', 'S'};
inline constexpr uint32_t kMapFormatVersion = 1;
inline constexpr size_t kMapHeaderBytes = 32;

// Every refusal of a map file; what() starts with the file's name and says
// why: not a map file, another format version, truncated, corrupt, or made
// for another camera, pyramid or vocabulary than the run's.
struct MapFileError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

// The file's bytes for a snapshot (header and payload).
std::string encode_atlas(const AtlasSnapshot& atlas);
// The snapshot in a file's bytes, checked (validate()) so that it can be
// adopted; `source` names the bytes in errors. Throws MapFileError.
AtlasSnapshot decode_atlas(const std::string& bytes, const std::string& source);

// The system's atlas (System::export_atlas) written to `path` through a
// temporary file and a rename, each write checked. Throws MapFileError.
void save_atlas(const System& system, const std::string& path);
// Reads and decodes `path`. Throws MapFileError.
AtlasSnapshot read_atlas(const std::string& path);
// read_atlas() and System::adopt_atlas(): the system starts in the file's
// atlas. Throws MapFileError naming the file, also for a mismatch.
void load_atlas(System& system, const std::string& path);

}  // namespace aie::slam::io
