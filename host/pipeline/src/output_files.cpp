#include "output_files.hpp"

#include <fcntl.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <climits>
#include <cstdlib>
#include <cstring>

namespace aie::pipeline {

namespace {

[[noreturn]] void fail(const std::string& path, const char* what, int error) {
  throw OutputError(path + ": " + what + ": " + std::strerror(error));
}

// Writes all of `size` bytes; false with errno set otherwise.
bool write_all(int fd, const char* data, size_t size) {
  while (size > 0) {
    const ssize_t n = ::write(fd, data, size);
    if (n < 0) {
      if (errno == EINTR) continue;
      return false;
    }
    if (n == 0) {
      errno = EIO;
      return false;
    }
    data += n;
    size -= static_cast<size_t>(n);
  }
  return true;
}

// Writes the whole content into an open descriptor and closes it; the
// descriptor is closed in every case.
void write_and_close(int fd, const std::string& path, const std::string& content) {
  if (!write_all(fd, content.data(), content.size())) {
    const int error = errno;
    ::close(fd);
    fail(path, "cannot write", error);
  }
  if (::close(fd) != 0) fail(path, "cannot write (close)", errno);
}

std::string parent_of(const std::string& path) {
  const size_t slash = path.find_last_of('/');
  if (slash == std::string::npos) return "";
  return path.substr(0, slash + 1);
}

std::string name_of(const std::string& path) {
  const size_t slash = path.find_last_of('/');
  return slash == std::string::npos ? path : path.substr(slash + 1);
}

}  // namespace

void write_file_atomically(const std::string& path, const std::string& content) {
  std::string target = path;
  struct stat st {};
  if (::stat(path.c_str(), &st) == 0) {
    if (S_ISDIR(st.st_mode)) throw OutputError(path + ": cannot write: it is a directory");
    if (!S_ISREG(st.st_mode)) {
      // A device or a pipe cannot be replaced by a rename: write into it.
      const int fd = ::open(path.c_str(), O_WRONLY | O_TRUNC | O_CLOEXEC);
      if (fd < 0) fail(path, "cannot open for writing", errno);
      write_and_close(fd, path, content);
      return;
    }
    struct stat link {};
    if (::lstat(path.c_str(), &link) == 0 && S_ISLNK(link.st_mode)) {
      char resolved[PATH_MAX];
      if (::realpath(path.c_str(), resolved) == nullptr) fail(path, "cannot resolve the link", errno);
      target = resolved;
    }
  }
  // Unique within the process and across processes: pid and a counter.
  static std::atomic<unsigned> counter{0};
  const std::string temporary = parent_of(target) + "." + name_of(target) + ".tmp-" +
                                std::to_string(::getpid()) + "-" + std::to_string(counter++);
  const int fd = ::open(temporary.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0666);
  if (fd < 0) fail(path, "cannot write", errno);
  try {
    write_and_close(fd, path, content);
  } catch (...) {
    ::unlink(temporary.c_str());
    throw;
  }
  if (::rename(temporary.c_str(), target.c_str()) != 0) {
    const int error = errno;
    ::unlink(temporary.c_str());
    fail(path, "cannot write (rename)", error);
  }
}

AppendedFile::AppendedFile(std::string path) : path_(std::move(path)) {
  fd_ = ::open(path_.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0666);
  if (fd_ < 0) fail(path_, "cannot write", errno);
}

AppendedFile::~AppendedFile() {
  if (fd_ >= 0) ::close(fd_);
}

void AppendedFile::append(const std::string& text) {
  if (fd_ < 0) throw OutputError(path_ + ": cannot write: the file is closed");
  if (!write_all(fd_, text.data(), text.size())) {
    const int error = errno;
    // Cut a partly written row off again; the file keeps its whole rows.
    if (::ftruncate(fd_, size_) == 0) ::lseek(fd_, size_, SEEK_SET);
    fail(path_, "cannot write", error);
  }
  size_ += static_cast<off_t>(text.size());
}

void AppendedFile::close() {
  if (fd_ < 0) return;
  const int fd = fd_;
  fd_ = -1;
  if (::close(fd) != 0) fail(path_, "cannot write (close)", errno);
}

OutputFolderLock::OutputFolderLock(const std::string& dir, bool force) {
  const std::string path = dir + "/" + kFileName;
  fd_ = ::open(path.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0666);
  if (fd_ < 0) {
    if (force) return;
    fail(path, "cannot create the output folder's lock", errno);
  }
  if (::flock(fd_, LOCK_EX | LOCK_NB) == 0) {
    held_ = true;
    return;
  }
  const int error = errno;
  if (force) return;
  ::close(fd_);
  fd_ = -1;
  if (error == EWOULDBLOCK)
    throw OutputError(dir + ": another run is writing into this folder (it holds " + path +
                      "); wait for it, choose another --out, or give --force");
  fail(path, "cannot lock", error);
}

OutputFolderLock::~OutputFolderLock() {
  if (fd_ >= 0) ::close(fd_);  // closing drops the lock
}

}  // namespace aie::pipeline
