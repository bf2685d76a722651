// Writing a run's files so that each is complete or absent, every write is
// checked (close included) and a failure names the file; and the lock that
// keeps two runs out of one output folder.
#pragma once

#include <sys/types.h>

#include <stdexcept>
#include <string>

namespace aie::pipeline {

// A write that failed; the message starts with the file's path.
struct OutputError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

// Writes `content` to a temporary file beside `path` and renames it over
// `path`, so that a reader sees the old file or the new one, never a part.
// A symbolic link to a regular file is kept and its target replaced; a path
// that is (or links to) something else, a device or a pipe, is written in
// place. Throws OutputError naming `path`.
void write_file_atomically(const std::string& path, const std::string& content);

// A file that grows as the run goes (frames.csv): each append reaches the file
// with write(2) before it returns, and one that cannot be written whole is cut
// off again, so the file always ends with whole rows. Throws OutputError.
class AppendedFile {
 public:
  explicit AppendedFile(std::string path);  // creates or empties the file
  ~AppendedFile();
  AppendedFile(const AppendedFile&) = delete;
  AppendedFile& operator=(const AppendedFile&) = delete;

  void append(const std::string& text);
  void close();  // idempotent
  const std::string& path() const { return path_; }

 private:
  std::string path_;
  int fd_ = -1;
  off_t size_ = 0;
};

// flock(2) on DIR/.aie-run.lock while it lives: a second run into the same
// folder is refused, and a lock file left by a killed run blocks nothing (the
// kernel drops a dead process's locks).
class OutputFolderLock {
 public:
  static constexpr const char* kFileName = ".aie-run.lock";
  // Throws OutputError when another process holds the lock, unless `force`
  // (then the run goes on without it).
  OutputFolderLock(const std::string& dir, bool force);
  ~OutputFolderLock();
  OutputFolderLock(const OutputFolderLock&) = delete;
  OutputFolderLock& operator=(const OutputFolderLock&) = delete;
  bool held() const { return held_; }

 private:
  int fd_ = -1;
  bool held_ = false;
};

}  // namespace aie::pipeline
