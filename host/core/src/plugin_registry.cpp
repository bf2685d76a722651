#include "aie/host/plugin_registry.hpp"

#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <sstream>

#include <boost/dll/runtime_symbol_info.hpp>
#include <boost/filesystem.hpp>

#ifndef AIE_INSTALL_PLUGIN_DIR
#define AIE_INSTALL_PLUGIN_DIR ""
#endif

namespace fs = boost::filesystem;

namespace aie::host {

namespace {

std::vector<std::string> split_path_list(const std::string& s) {
  std::vector<std::string> out;
  size_t start = 0;
  while (start <= s.size()) {
    const size_t end = s.find(':', start);
    const std::string part = s.substr(start, end == std::string::npos ? std::string::npos : end - start);
    if (!part.empty()) out.push_back(part);
    if (end == std::string::npos) break;
    start = end + 1;
  }
  return out;
}

// Names the plugins that this project builds, so a mission naming one that is
// missing here can say it is not built rather than merely unknown.
bool is_builtin_name(const std::string& name) {
  static const char* builtin[] = {"aquavisnet", "clahe_sub", "dcp_uti", "fusion"};
  return std::find(std::begin(builtin), std::end(builtin), name) != std::end(builtin);
}


std::string to_hex(const std::string& bytes) {
  static const char* digits = "0123456789abcdef";
  std::string out;
  out.reserve(bytes.size() * 2);
  for (unsigned char c : bytes) {
    out += digits[c >> 4];
    out += digits[c & 15];
  }
  return out;
}

bool from_hex(const std::string& hex, std::string& out) {
  if (hex.size() % 2) return false;
  auto nibble = [](char c) { return c >= '0' && c <= '9' ? c - '0' : c >= 'a' && c <= 'f' ? c - 'a' + 10 : -1; };
  out.clear();
  for (size_t i = 0; i < hex.size(); i += 2) {
    const int hi = nibble(hex[i]), lo = nibble(hex[i + 1]);
    if (hi < 0 || lo < 0) return false;
    out += static_cast<char>(hi * 16 + lo);
  }
  return true;
}

// One line of text: tabs and newlines of a reason would break the cache's lines.
std::string one_line(std::string s) {
  for (char& c : s)
    if (c == '\n' || c == '\t' || c == '\r') c = ' ';
  while (!s.empty() && s.back() == ' ') s.pop_back();
  return s;
}

// What a scan found: a descriptor, or why the file is refused.
struct ScanResult {
  bool ok = false;
  aie::v1::PluginDescriptor descriptor;
  std::string reason;
  // False when the verdict is not the file's alone (the scanner could not
  // start, a timeout on a loaded machine): it is not cached, the next command
  // scans the file again.
  bool cacheable = true;
};

// The scanner's first line, written before it loads the file: without it a
// scanning process that ended never got to the plugin.
constexpr const char* kScanStarted = "started\n";

// The scanner's message after its started line ("ok\n<hex>" or
// "refused\n<reason>"), or a cache line's; false when it is not one.
bool parse_scan_message(const std::string& msg, ScanResult& r) {
  const size_t nl = msg.find('\n');
  if (nl == std::string::npos) return false;
  const std::string head = msg.substr(0, nl), body = msg.substr(nl + 1);
  if (head == "refused") {
    r.ok = false;
    r.reason = one_line(body);
    return !r.reason.empty();
  }
  std::string bytes;
  if (head != "ok" || !from_hex(body, bytes) || !r.descriptor.ParseFromString(bytes)) return false;
  r.ok = !r.descriptor.name().empty();
  return r.ok;
}

// Reads the file in a child process: the scanner executable when there is
// one, else a fork of this process; the child's stdout goes to stderr so
// that a plugin printing cannot garble a command's output.
ScanResult scan_in_subprocess(const std::string& path, double timeout_s) {
  ScanResult r;
  int fds[2];
  if (::pipe2(fds, O_CLOEXEC) != 0) {
    r.reason = path + ": cannot scan: pipe: " + std::strerror(errno);
    r.cacheable = false;
    return r;
  }
  const std::string scanner = plugin_host_executable();
  const std::string fd_text = std::to_string(fds[1]);  // made before fork: the child only execs
  const pid_t pid = ::fork();
  if (pid < 0) {
    ::close(fds[0]);
    ::close(fds[1]);
    r.reason = path + ": cannot scan: fork: " + std::strerror(errno);
    r.cacheable = false;
    return r;
  }
  if (pid == 0) {
    ::close(fds[0]);
    ::dup2(STDERR_FILENO, STDOUT_FILENO);
    if (!scanner.empty()) {
      ::fcntl(fds[1], F_SETFD, 0);
      ::execl(scanner.c_str(), scanner.c_str(), "scan", fd_text.c_str(), path.c_str(), static_cast<char*>(nullptr));
    }
    ::_exit(scan_plugin_to_fd(fds[1], path));
  }
  ::close(fds[1]);
  std::string msg;
  bool timed_out = false;
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::duration<double>(timeout_s);
  char buf[4096];
  while (true) {
    const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(deadline - std::chrono::steady_clock::now());
    if (left.count() <= 0) {
      timed_out = true;
      break;
    }
    pollfd p{fds[0], POLLIN, 0};
    const int n = ::poll(&p, 1, static_cast<int>(left.count()));
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) {
      timed_out = n == 0;
      break;
    }
    const ssize_t got = ::read(fds[0], buf, sizeof buf);
    if (got < 0 && errno == EINTR) continue;
    if (got <= 0) break;
    msg.append(buf, static_cast<size_t>(got));
  }
  ::close(fds[0]);
  if (timed_out) ::kill(pid, SIGKILL);
  int status = 0;
  while (::waitpid(pid, &status, 0) < 0 && errno == EINTR) {
  }
  if (timed_out) {
    std::ostringstream o;
    o << path << ": loading it took longer than " << timeout_s << " s (its initialiser hangs?); refused";
    r.reason = o.str();
    r.cacheable = false;  // a slow machine, perhaps: try again next time
    return r;
  }
  const bool started = msg.rfind(kScanStarted, 0) == 0;
  if (started) msg.erase(0, std::strlen(kScanStarted));
  if (started && parse_scan_message(msg, r)) return r;
  r.ok = false;
  if (!started) {
    // The scanner itself failed (e.g. exit 127: its own libraries missing
    // while they are rebuilt); nothing is known about the plugin yet.
    r.reason = path + ": not scanned: the plugin scanner " + (scanner.empty() ? std::string("child") : scanner) +
               " ended before it loaded the file (" +
               (WIFSIGNALED(status) ? signal_name(WTERMSIG(status)) : "exit status " + std::to_string(WEXITSTATUS(status))) +
               ")";
    r.cacheable = false;
  } else if (WIFSIGNALED(status)) {
    r.reason = path + ": loading it killed the scanning process with " + signal_name(WTERMSIG(status)) +
               (WTERMSIG(status) == SIGABRT ? " (an exception or abort in its initialiser?)" : "");
  } else if (WIFEXITED(status)) {
    r.reason = path + ": loading it ended the scanning process (exit status " +
               std::to_string(WEXITSTATUS(status)) + ") before it could be read";
  } else {
    r.reason = path + ": refused: the scanning process sent no descriptor";
  }
  return r;
}

// The cache key of a file: size and modification time in ns.
std::string file_stamp(const std::string& path) {
  struct stat st {};
  if (::stat(path.c_str(), &st) != 0) return "";
  return std::to_string(static_cast<long long>(st.st_size)) + "\t" +
         std::to_string(static_cast<long long>(st.st_mtim.tv_sec) * 1000000000LL + st.st_mtim.tv_nsec);
}

// The first line of a cache file; another host ABI or cache format (2: the
// scanner's started line) rebuilds the cache.
std::string cache_header() { return "aie-plugin-cache 2 abi " + std::to_string(AIE_ABI_VERSION); }

// Cache lines: path TAB size TAB mtime TAB (ok TAB hex | refused TAB reason).
bool parse_cache_line(const std::string& line, std::string& path, std::string& stamp, ScanResult& r) {
  std::vector<std::string> f;
  size_t start = 0;
  while (true) {
    const size_t tab = line.find('\t', start);
    f.push_back(line.substr(start, tab == std::string::npos ? std::string::npos : tab - start));
    if (tab == std::string::npos) break;
    start = tab + 1;
  }
  if (f.size() != 5 || f[0].empty()) return false;
  path = f[0];
  stamp = f[1] + "\t" + f[2];
  return parse_scan_message(f[3] + "\n" + f[4], r);
}

}  // namespace

std::string signal_name(int sig) {
  switch (sig) {
    case SIGSEGV: return "SIGSEGV";
    case SIGABRT: return "SIGABRT";
    case SIGBUS: return "SIGBUS";
    case SIGFPE: return "SIGFPE";
    case SIGILL: return "SIGILL";
    case SIGKILL: return "SIGKILL";
    default: return "signal " + std::to_string(sig);
  }
}

std::string plugin_cache_file() {
  if (const char* env = std::getenv("AIE_PLUGIN_CACHE")) return env;
  if (const char* xdg = std::getenv("XDG_CACHE_HOME"); xdg && *xdg) return std::string(xdg) + "/aie/plugins.cache";
  if (const char* home = std::getenv("HOME"); home && *home) return std::string(home) + "/.cache/aie/plugins.cache";
  return "";
}

std::string plugin_host_executable() {
  if (const char* env = std::getenv("AIE_PLUGIN_SCANNER")) return env;
  boost::system::error_code ec;
  const fs::path exe_dir = boost::dll::program_location(ec).parent_path();
  if (ec) return "";
  for (const fs::path& p : {exe_dir / "aie-plugin-host", exe_dir / ".." / "libexec" / "aie" / "aie-plugin-host"}) {
    if (fs::is_regular_file(p, ec) && ::access(p.c_str(), X_OK) == 0) return p.lexically_normal().string();
  }
  return "";
}

int scan_plugin_to_fd(int fd, const std::string& path) {
  // Said before loading, so the host can tell a plugin that ends the process
  // from a scanner that never ran.
  for (size_t done = 0, size = std::strlen(kScanStarted); done < size;) {
    const ssize_t n = ::write(fd, kScanStarted + done, size - done);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) return 1;
    done += static_cast<size_t>(n);
  }
  std::string msg;
  try {
    const auto lib = PluginLibrary::load(path);
    msg = "ok\n" + to_hex(lib->descriptor().SerializeAsString());
  } catch (const std::exception& e) {
    // The loader's own errors name the file; an exception thrown out of the
    // plugin's initialiser through dlopen (as it is under ASan) does not.
    const std::string what = e.what();
    msg = "refused\n" + (what.find(path) != std::string::npos ? what : path + ": loading it threw: " + what);
  } catch (...) {
    msg = "refused\n" + path + ": loading it threw something that is not a std::exception";
  }
  size_t done = 0;
  while (done < msg.size()) {
    const ssize_t n = ::write(fd, msg.data() + done, msg.size() - done);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) return 1;
    done += static_cast<size_t>(n);
  }
  return 0;
}

PluginRegistry PluginRegistry::discover(const Options& options, const ScanOptions& scan) {
  PluginRegistry r;
  r.scan_options_ = scan;
  r.cache_file_ = scan.cache_file ? *scan.cache_file : plugin_cache_file();
  if (!r.cache_file_.empty()) {
    // A cache that is not ours or has a malformed line is dropped whole and rebuilt.
    std::ifstream in(r.cache_file_);
    std::string line;
    bool good = static_cast<bool>(std::getline(in, line)) && line == cache_header();
    std::map<std::string, std::string> lines;
    while (good && std::getline(in, line)) {
      std::string path, stamp;
      ScanResult sr;
      good = parse_cache_line(line, path, stamp, sr);
      if (good) lines[path] = line;
    }
    if (good) r.cache_.swap(lines);
    r.cache_dirty_ = !good && in.is_open();
  }
  std::vector<std::string> dirs = options.extra_dirs;
  if (options.use_environment) {
    if (const char* env = std::getenv("AIE_PLUGIN_PATH")) {
      for (auto& d : split_path_list(env)) dirs.push_back(d);
    }
  }
  if (options.use_default_dirs) {
    boost::system::error_code ec;
    const fs::path exe_dir = boost::dll::program_location(ec).parent_path();
    if (!ec) {
      dirs.push_back((exe_dir / ".." / "plugins").lexically_normal().string());
      dirs.push_back((exe_dir / ".." / "lib" / "aie" / "plugins").lexically_normal().string());
    }
    if (std::string(AIE_INSTALL_PLUGIN_DIR).size() > 0) dirs.push_back(AIE_INSTALL_PLUGIN_DIR);
  }
  for (const auto& d : dirs) r.add_path(d);
  r.save_cache();
  return r;
}

void PluginRegistry::add_path(const std::string& path) {
  ++search_entry_;
  boost::system::error_code ec;
  if (fs::is_directory(path, ec)) {
    add_dir(path);
  } else if (fs::exists(path, ec)) {
    add_file(path);
  } else {
    dirs_.push_back(path + " (missing)");
  }
}

void PluginRegistry::add_dir(const std::string& dir) {
  boost::system::error_code ec;
  const std::string canon = fs::canonical(dir, ec).string();
  if (std::find(dirs_.begin(), dirs_.end(), canon) != dirs_.end()) return;
  dirs_.push_back(canon);
  std::vector<std::string> files;
  for (fs::directory_iterator it(canon, ec), end; !ec && it != end; it.increment(ec)) {
    if (it->path().extension() == ".so") files.push_back(it->path().string());
  }
  std::sort(files.begin(), files.end());  // deterministic order
  for (const auto& f : files) add_file(f);
}

void PluginRegistry::add_file(const std::string& path) {
  boost::system::error_code ec;
  const std::string canon = fs::exists(path, ec) ? fs::canonical(path, ec).string() : path;
  if (seen_files_.count(canon)) return;
  seen_files_[canon] = true;
  ScanResult scan;
  const std::string stamp = file_stamp(canon);
  bool cached = false;
  if (auto c = cache_.find(canon); c != cache_.end() && !stamp.empty()) {
    std::string cpath, cstamp;
    cached = parse_cache_line(c->second, cpath, cstamp, scan) && cstamp == stamp;
  }
  if (!cached) {
    scan = scan_in_subprocess(canon, scan_options_.timeout_s);
    if (!cache_file_.empty() && !stamp.empty() && scan.cacheable) {
      cache_[canon] = canon + "\t" + stamp + "\t" +
                      (scan.ok ? "ok\t" + to_hex(scan.descriptor.SerializeAsString()) : "refused\t" + one_line(scan.reason));
      cache_dirty_ = true;
    }
  }
  if (!scan.ok) {
    rejections_.push_back({canon, scan.reason});
    return;
  }
  PluginEntry lib{canon, scan.descriptor};
  const std::string name = lib.name();
  // A copy in a later search entry is shadowed by the earlier one, as
  // --plugin-path's "searched before" promises; two in one entry are ambiguous.
  if (auto first = entry_of_.find(name); first != entry_of_.end() && first->second < search_entry_) {
    const auto kept = entries_.find(name);
    rejections_.push_back({canon, "shadowed by plugin '" + name + "' " +
                                      (kept != entries_.end() ? "in " + kept->second.path + ", " : "") +
                                      "earlier in the search path"});
    return;
  }
  entry_of_.emplace(name, search_entry_);
  if (ambiguous_.count(name)) {
    ambiguous_[name].push_back(canon);
    rejections_.push_back({canon, "another file also declares plugin '" + name + "'"});
    return;
  }
  auto it = entries_.find(name);
  if (it != entries_.end()) {
    const std::string first = it->second.path;
    ambiguous_[name] = {first, canon};
    rejections_.push_back({first, "two plugins named '" + name + "': " + first + " and " + canon + "; remove one"});
    rejections_.push_back({canon, "two plugins named '" + name + "': " + first + " and " + canon + "; remove one"});
    entries_.erase(it);
    return;
  }
  entries_.emplace(name, std::move(lib));
}

void PluginRegistry::save_cache() const {
  if (cache_file_.empty() || !cache_dirty_) return;
  // Best effort: a cache that cannot be written only makes the next command scan again.
  boost::system::error_code ec;
  const fs::path file(cache_file_);
  if (file.has_parent_path()) fs::create_directories(file.parent_path(), ec);
  const std::string tmp = cache_file_ + ".tmp." + std::to_string(::getpid());
  {
    std::ofstream out(tmp, std::ios::trunc);
    out << cache_header() << '\n';
    for (const auto& kv : cache_) out << kv.second << '\n';
    out.close();
    if (!out) {
      fs::remove(tmp, ec);
      return;
    }
  }
  if (std::rename(tmp.c_str(), cache_file_.c_str()) != 0) fs::remove(tmp, ec);
}

const PluginEntry* PluginRegistry::entry(const std::string& name) const {
  auto it = entries_.find(name);
  return it == entries_.end() ? nullptr : &it->second;
}

std::vector<PluginEntry> PluginRegistry::entries() const {
  std::vector<PluginEntry> out;
  for (const auto& kv : entries_) out.push_back(kv.second);
  return out;
}

std::vector<std::string> PluginRegistry::loaded_paths() const {
  std::lock_guard<std::mutex> lock(*load_mutex_);
  std::vector<std::string> out;
  for (const auto& kv : loaded_) out.push_back(kv.second->path());
  return out;
}

std::string PluginRegistry::available_names() const {
  std::string s;
  for (const auto& kv : entries_) s += (s.empty() ? "" : ", ") + kv.first;
  return s.empty() ? "none" : s;
}

PluginLibraryPtr PluginRegistry::get(const std::string& name) const {
  auto it = entries_.find(name);
  if (it != entries_.end()) {
    std::lock_guard<std::mutex> lock(*load_mutex_);
    auto done = loaded_.find(name);
    if (done != loaded_.end()) return done->second;
    auto lib = PluginLibrary::load(it->second.path);
    if (lib->name() != name)
      throw PluginError(it->second.path + ": declares plugin '" + lib->name() + "' now but '" + name +
                        "' when it was scanned; run the command again");
    loaded_.emplace(name, lib);
    return lib;
  }
  auto amb = ambiguous_.find(name);
  if (amb != ambiguous_.end()) {
    std::string files;
    for (const auto& f : amb->second) files += (files.empty() ? "" : ", ") + f;
    throw PluginError("plugin '" + name + "' is ambiguous: declared by " + files + "; remove all but one");
  }
  std::string msg = "plugin '" + name + "' not found";
  if (is_builtin_name(name)) msg += " (it is part of this project but is not built or installed here)";
  for (const auto& rj : rejections_) {
    if (fs::path(rj.path).stem().string() == name) msg += "; " + rj.path + " was refused: " + rj.reason;
  }
  msg += "; available: " + available_names();
  std::string where;
  for (const auto& d : dirs_) where += (where.empty() ? "" : ", ") + d;
  msg += "; searched: " + (where.empty() ? std::string("nothing") : where);
  throw PluginError(msg);
}

PluginLibraryPtr PluginRegistry::get(const std::string& name, aie_plugin_kind kind, const std::string& slot) const {
  // The kind is checked from the scan, so that a plugin in the wrong slot is never loaded.
  if (const PluginEntry* e = entry(name); e && e->kind() != kind)
    throw PluginError("plugin '" + name + "' (" + e->path + ") is " + a_kind(e->kind()) +
                      ", but it is used as the " + slot + ", which needs " + a_kind(kind));
  return get(name);
}

std::vector<PluginLibraryPtr> PluginRegistry::plugins() const {
  std::vector<PluginLibraryPtr> out;
  for (const auto& kv : entries_) out.push_back(get(kv.first));
  return out;
}

}  // namespace aie::host
