#include "aie/slam/io/map_file.hpp"

#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <fstream>

#include "atlas_proto.hpp"

namespace aie::slam::io {

namespace {

// The checksum: FNV-1a 64, as the vocabulary's identity is (no other library needed).
uint64_t fnv1a64(const char* data, size_t size) {
  uint64_t h = 14695981039346656037ull;
  for (size_t i = 0; i < size; ++i) {
    h ^= static_cast<unsigned char>(data[i]);
    h *= 1099511628211ull;
  }
  return h;
}

void put_le(std::string& out, uint64_t v, int bytes) {
  for (int i = 0; i < bytes; ++i) out.push_back(static_cast<char>((v >> (8 * i)) & 0xff));
}
uint64_t get_le(const char* p, int bytes) {
  uint64_t v = 0;
  for (int i = 0; i < bytes; ++i) v |= static_cast<uint64_t>(static_cast<unsigned char>(p[i])) << (8 * i);
  return v;
}

[[noreturn]] void refuse(const std::string& source, const std::string& why) {
  throw MapFileError(source + ": " + why);
}

std::string errno_text() { return std::strerror(errno); }

// Writes all of `data` to `fd`; false on a failed or short write.
bool write_all(int fd, const char* data, size_t size) {
  while (size > 0) {
    const ssize_t n = ::write(fd, data, size);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) return false;
    data += n;
    size -= static_cast<size_t>(n);
  }
  return true;
}

}  // namespace

std::string encode_atlas(const AtlasSnapshot& atlas) {
  v1::Atlas message;
  to_proto(atlas, message);
  std::string payload;
  if (!message.SerializeToString(&payload)) throw MapFileError("map file: the atlas could not be serialised");
  std::string out(kMapFileMagic, sizeof kMapFileMagic);
  put_le(out, kMapFormatVersion, 4);
  put_le(out, 0, 4);  // reserved (flags)
  put_le(out, payload.size(), 8);
  put_le(out, fnv1a64(payload.data(), payload.size()), 8);
  out += payload;
  return out;
}

AtlasSnapshot decode_atlas(const std::string& bytes, const std::string& source) {
  if (bytes.size() < sizeof kMapFileMagic || std::memcmp(bytes.data(), kMapFileMagic, sizeof kMapFileMagic) != 0)
    refuse(source, "not an aie map file (it does not start with AIEATLAS)");
  if (bytes.size() < kMapHeaderBytes) refuse(source, "truncated: the header is cut short");
  const uint64_t version = get_le(bytes.data() + 8, 4);
  if (version != kMapFormatVersion)
    refuse(source, "map format version " + std::to_string(version) + ", this build reads version " +
                       std::to_string(kMapFormatVersion) + " only");
  const uint64_t size = get_le(bytes.data() + 16, 8);
  const uint64_t checksum = get_le(bytes.data() + 24, 8);
  const uint64_t have = bytes.size() - kMapHeaderBytes;
  if (have < size)
    refuse(source, "truncated: the header says " + std::to_string(size) + " bytes of atlas, the file has " +
                       std::to_string(have));
  if (have > size) refuse(source, "corrupt: " + std::to_string(have - size) + " bytes after the atlas");
  const char* payload = bytes.data() + kMapHeaderBytes;
  if (fnv1a64(payload, size) != checksum) refuse(source, "corrupt: the checksum does not match the atlas's bytes");
  v1::Atlas message;
  if (size > static_cast<uint64_t>(INT32_MAX) || !message.ParseFromArray(payload, static_cast<int>(size)))
    refuse(source, "corrupt: the atlas does not parse");
  AtlasSnapshot atlas;
  if (std::string why = from_proto(message, atlas); !why.empty()) refuse(source, "corrupt: " + why);
  if (std::string why = validate(atlas); !why.empty()) refuse(source, "corrupt: " + why);
  return atlas;
}

void save_atlas(const System& system, const std::string& path) {
  const std::string bytes = encode_atlas(system.export_atlas());
  // A temporary beside the file, renamed over it: a reader sees the old map or the new one.
  const std::string tmp = path + ".tmp" + std::to_string(::getpid());
  const int fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd < 0) refuse(path, "cannot be written: " + errno_text());
  const bool written = write_all(fd, bytes.data(), bytes.size());
  const std::string write_error = written ? "" : errno_text();
  const bool closed = ::close(fd) == 0;
  if (!written || !closed) {
    const std::string why = !written ? write_error : errno_text();
    ::unlink(tmp.c_str());
    refuse(path, "cannot be written: " + why);
  }
  if (::rename(tmp.c_str(), path.c_str()) != 0) {
    const std::string why = errno_text();
    ::unlink(tmp.c_str());
    refuse(path, "cannot be written: " + why);
  }
}

AtlasSnapshot read_atlas(const std::string& path) {
  std::ifstream in(path, std::ios::binary | std::ios::ate);
  if (!in) refuse(path, "cannot be read: " + errno_text());
  // One read of the whole file: a map is megabytes.
  const std::streamoff size = in.tellg();
  if (size < 0) refuse(path, "cannot be read");
  std::string bytes(static_cast<size_t>(size), '\0');
  in.seekg(0);
  if (!in.read(bytes.data(), size)) refuse(path, "cannot be read");
  return decode_atlas(bytes, path);
}

void load_atlas(System& system, const std::string& path) {
  const AtlasSnapshot atlas = read_atlas(path);
  try {
    system.adopt_atlas(atlas);
  } catch (const AtlasMismatch& e) {
    refuse(path, std::string("not for this run: ") + e.what());
  }
}

}  // namespace aie::slam::io
