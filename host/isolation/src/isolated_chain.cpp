#include "aie/isolation/isolated_chain.hpp"

#include <dlfcn.h>
#include <execinfo.h>
#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <sys/mman.h>
#include <sys/prctl.h>
#include <sys/socket.h>
#include <sys/stat.h>
#include <sys/syscall.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <chrono>
#include <cstdlib>
#include <cstring>
#include <memory>
#include <new>
#include <sstream>
#include <thread>

#include <opencv2/imgproc.hpp>

#include "aie/host/mission.hpp"
#include "aie/host/plugin_registry.hpp"

namespace aie::isolation {

using aie::host::PluginError;

namespace {

// The start of the shared region: what the child's handlers found out about
// its own end, read by the host once the child is gone.
struct ShmHeader {
  std::atomic<int> culprit_set;
  char culprit[128];  // the plugin's name
  char what[32];      // "SIGSEGV", "exit", "time limit"
};
constexpr size_t kHeaderBytes = 4096;
static_assert(sizeof(ShmHeader) <= kHeaderBytes, "the header fits its page");
constexpr size_t kMinFrameBytes = 640 * 480 * 3;
constexpr size_t kMaxMessage = 1 << 20;
constexpr double kStartTimeoutS = 120;  // loading models can be slow; a hang is still caught

struct Request {
  uint64_t index;
  double timestamp;
  int32_t rows, cols;
};

struct ResponseHead {
  int32_t status;  // 0 a FrameEnhancement follows, 1 an error message follows
  int32_t image_is_input;
  int32_t rows, cols, type;
};

// A byte buffer of fields: numbers as they are in memory (one machine), strings length-first.
struct Writer {
  std::string out;
  template <class T>
  void pod(const T& v) {
    out.append(reinterpret_cast<const char*>(&v), sizeof v);
  }
  void str(const std::string& s) {
    pod(static_cast<uint64_t>(s.size()));
    out += s;
  }
  void proto(const google::protobuf::MessageLite& m) { str(m.SerializeAsString()); }
};

struct Reader {
  const char* p;
  const char* end;
  template <class T>
  T pod() {
    T v{};
    if (static_cast<size_t>(end - p) < sizeof v) throw PluginError("the plugin host sent a truncated result");
    std::memcpy(&v, p, sizeof v);
    p += sizeof v;
    return v;
  }
  std::string str() {
    const auto n = pod<uint64_t>();
    if (static_cast<uint64_t>(end - p) < n) throw PluginError("the plugin host sent a truncated result");
    std::string s(p, n);
    p += n;
    return s;
  }
  template <class M>
  void proto(M& m) {
    if (!m.ParseFromString(str())) throw PluginError("the plugin host sent a malformed result");
  }
};

std::string serialize(const aie::host::FrameEnhancement& r) {
  Writer w;
  w.str(r.label);
  w.proto(r.classification);
  w.proto(r.assessment);
  w.proto(r.plan);
  w.str(r.chain);
  w.pod(static_cast<uint64_t>(r.steps.size()));
  for (const auto& s : r.steps) {
    w.str(s.plugin);
    w.proto(s.overrides);
    w.proto(s.metrics);
    w.pod(s.ms);
  }
  for (double v : {r.classify_ms, r.assess_ms, r.plan_ms, r.enhance_ms, r.total_ms}) w.pod(v);
  w.pod(static_cast<uint8_t>(r.failed));
  w.str(r.error);
  return w.out;
}

void deserialize(Reader& in, aie::host::FrameEnhancement& r) {
  r.label = in.str();
  in.proto(r.classification);
  in.proto(r.assessment);
  in.proto(r.plan);
  r.chain = in.str();
  const auto n = in.pod<uint64_t>();
  if (n > 10000) throw PluginError("the plugin host sent a malformed result");
  r.steps.resize(n);
  for (auto& s : r.steps) {
    s.plugin = in.str();
    in.proto(s.overrides);
    in.proto(s.metrics);
    s.ms = in.pod<double>();
  }
  for (double* v : {&r.classify_ms, &r.assess_ms, &r.plan_ms, &r.enhance_ms, &r.total_ms}) *v = in.pod<double>();
  r.failed = in.pod<uint8_t>() != 0;
  r.error = in.str();
}

bool send_all(int fd, const std::string& msg) {
  while (true) {
    const ssize_t n = ::send(fd, msg.data(), msg.size(), MSG_NOSIGNAL);
    if (n < 0 && errno == EINTR) continue;
    return n == static_cast<ssize_t>(msg.size());
  }
}

// One message; "" with *eof at the peer's end, or *timed_out past the deadline.
std::string receive(int fd, double timeout_s, bool* eof, bool* timed_out) {
  *eof = *timed_out = false;
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::duration<double>(timeout_s);
  while (true) {
    const auto left =
        std::chrono::duration_cast<std::chrono::milliseconds>(deadline - std::chrono::steady_clock::now()).count();
    if (left <= 0) {
      *timed_out = true;
      return "";
    }
    pollfd p{fd, POLLIN, 0};
    const int r = ::poll(&p, 1, static_cast<int>(left));
    if (r < 0 && errno == EINTR) continue;  // a stop signal: the frame loop looks at it after this frame
    if (r < 0) {
      *eof = true;
      return "";
    }
    if (r == 0) continue;
    std::string buf(kMaxMessage, '\0');
    const ssize_t n = ::recv(fd, buf.data(), buf.size(), 0);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) {
      *eof = true;
      return "";
    }
    buf.resize(static_cast<size_t>(n));
    return buf;
  }
}

// ---- the child's side ----

struct PluginFile {
  char path[4096];
  char name[128];
};
PluginFile g_files[256];
int g_file_count = 0;
ShmHeader* g_header = nullptr;
volatile sig_atomic_t g_in_frame = 0;

void copy_text(char* to, size_t size, const char* from) {
  size_t i = 0;
  for (; from[i] != '\0' && i + 1 < size; ++i) to[i] = from[i];
  to[i] = '\0';
}

// The innermost frame of the stack that lies in a plugin file names the
// culprit (backtrace and dladdr from a handler: the child ends anyway).
void note_culprit(const char* what) {
  if (g_header == nullptr || g_header->culprit_set.load()) return;
  void* frames[128];
  const int n = ::backtrace(frames, 128);
  for (int i = 0; i < n && g_header->culprit[0] == '\0'; ++i) {
    Dl_info info{};
    if (::dladdr(frames[i], &info) == 0 || info.dli_fname == nullptr) continue;
    for (int f = 0; f < g_file_count; ++f) {
      if (std::strcmp(info.dli_fname, g_files[f].path) == 0) {
        copy_text(g_header->culprit, sizeof g_header->culprit, g_files[f].name);
        break;
      }
    }
  }
  copy_text(g_header->what, sizeof g_header->what, what);
  g_header->culprit_set.store(1);
}

void on_fatal_signal(int sig) {
  // SA_RESETHAND: returning re-raises (or re-faults) with the default action.
  note_culprit(sig == SIGSEGV ? "SIGSEGV" : sig == SIGABRT ? "SIGABRT" : sig == SIGBUS ? "SIGBUS"
               : sig == SIGFPE ? "SIGFPE" : "SIGILL");
}

void on_time_limit(int) {
  note_culprit("time limit");
  ::_exit(124);
}

void on_exit_call() {
  if (g_in_frame) note_culprit("exit");
}

void install_handlers() {
  void* warm[4];
  ::backtrace(warm, 4);  // loads the unwinder now, not inside a handler
  static char alt_stack[1 << 16];
  stack_t ss{};
  ss.ss_sp = alt_stack;
  ss.ss_size = sizeof alt_stack;
  ::sigaltstack(&ss, nullptr);
  struct sigaction sa {};
  sa.sa_handler = &on_fatal_signal;
  sa.sa_flags = SA_RESETHAND | SA_ONSTACK;
  for (int sig : {SIGSEGV, SIGABRT, SIGBUS, SIGFPE, SIGILL}) ::sigaction(sig, &sa, nullptr);
  sa.sa_handler = &on_time_limit;
  sa.sa_flags = SA_ONSTACK;
  ::sigaction(SIGUSR2, &sa, nullptr);
  std::atexit(&on_exit_call);
}

}  // namespace

int serve_chain(int argc, char** argv) {
  if (argc < 4) return 2;
  const int ctrl = std::atoi(argv[0]);
  const int shm_fd = std::atoi(argv[1]);
  const uint64_t run_id = std::strtoull(argv[2], nullptr, 10);
  const std::string mission_name = argv[3];
  std::vector<std::string> plugin_paths(argv + 4, argv + argc);
  ::prctl(PR_SET_PDEATHSIG, SIGKILL);  // never outlive the host
  struct stat st {};
  if (::fstat(shm_fd, &st) != 0) return 2;
  const size_t shm_size = static_cast<size_t>(st.st_size);
  void* shm = ::mmap(nullptr, shm_size, PROT_READ | PROT_WRITE, MAP_SHARED, shm_fd, 0);
  if (shm == MAP_FAILED) return 2;
  g_header = static_cast<ShmHeader*>(shm);
  const size_t capacity = (shm_size - kHeaderBytes) / 2;
  uint8_t* input = static_cast<uint8_t*>(shm) + kHeaderBytes;
  uint8_t* output = input + capacity;
  install_handlers();

  std::unique_ptr<aie::host::PluginRegistry> registry;
  std::unique_ptr<aie::host::EnhancementChain> chain;
  try {
    auto mission = aie::host::load_mission(mission_name);
    aie::host::PluginRegistry::Options ro;
    ro.extra_dirs = plugin_paths;
    for (const auto& d : mission.plugin_dirs()) ro.extra_dirs.push_back(d);
    registry = std::make_unique<aie::host::PluginRegistry>(aie::host::PluginRegistry::discover(ro));
    for (const auto& e : registry->entries()) {
      if (g_file_count == static_cast<int>(std::size(g_files))) break;
      copy_text(g_files[g_file_count].path, sizeof g_files[0].path, e.path.c_str());
      copy_text(g_files[g_file_count].name, sizeof g_files[0].name, e.name().c_str());
      ++g_file_count;
    }
    aie::host::validate_mission(mission, *registry);
    g_in_frame = 1;  // a plugin's create() that exits is a culprit as well
    chain = std::make_unique<aie::host::EnhancementChain>(mission, *registry,
                                                          aie::host::EnhancementChain::Options{false, run_id});
    g_in_frame = 0;
  } catch (const std::exception& e) {
    send_all(ctrl, std::string("E") + e.what());
    ::_exit(3);
  }
  if (!send_all(ctrl, "R")) ::_exit(3);

  std::string buf(kMaxMessage, '\0');
  while (true) {
    const ssize_t n = ::recv(ctrl, buf.data(), buf.size(), 0);
    if (n < 0 && errno == EINTR) continue;
    if (n != static_cast<ssize_t>(sizeof(Request))) break;  // the host is gone or done
    Request req;
    std::memcpy(&req, buf.data(), sizeof req);
    ResponseHead head{};
    std::string body;
    g_in_frame = 1;
    try {
      if (static_cast<size_t>(req.rows) * static_cast<size_t>(req.cols) * 3 > capacity)
        throw PluginError("frame larger than the shared region");
      const cv::Mat in(req.rows, req.cols, CV_8UC3, input);
      const auto r = chain->process(in, req.index, req.timestamp);
      const size_t bytes = r.image.total() * r.image.elemSize();
      head.image_is_input = r.image.data == input;
      head.rows = r.image.rows;
      head.cols = r.image.cols;
      head.type = r.image.type();
      if (!head.image_is_input) {
        if (bytes > capacity) throw PluginError("the enhanced frame is larger than the shared region");
        cv::Mat out(r.image.rows, r.image.cols, r.image.type(), output);
        r.image.copyTo(out);
      }
      body = serialize(r);
    } catch (const std::exception& e) {
      head = ResponseHead{};
      head.status = 1;
      body = e.what();
    }
    g_in_frame = 0;
    std::string msg(reinterpret_cast<const char*>(&head), sizeof head);
    msg += body;
    if (!send_all(ctrl, msg)) break;
  }
  // _exit: plugins' static destructors have no say in how the child ends.
  chain.reset();
  ::_exit(0);
}

// ---- the host's side ----

IsolatedChain::IsolatedChain(Options options) : options_(std::move(options)) { start(kMinFrameBytes); }

IsolatedChain::~IsolatedChain() { stop_child(); }

void IsolatedChain::stop_child() {
  if (ctrl_ >= 0) ::close(ctrl_);  // the child sees the end and exits
  ctrl_ = -1;
  if (pid_ > 0) {
    int status = 0;
    // A child stuck in a plugin's destructor is not waited for long.
    for (int i = 0; i < 200 && ::waitpid(pid_, &status, WNOHANG) == 0; ++i)
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
    if (::waitpid(pid_, &status, WNOHANG) == 0) {
      ::kill(pid_, SIGKILL);
      ::waitpid(pid_, &status, 0);
    }
  }
  pid_ = -1;
  if (shm_ != nullptr) ::munmap(shm_, shm_size_);
  shm_ = nullptr;
  if (shm_fd_ >= 0) ::close(shm_fd_);
  shm_fd_ = -1;
}

void IsolatedChain::start(size_t frame_bytes) {
  const std::string exe = aie::host::plugin_host_executable();
  if (exe.empty())
    throw PluginError("isolated plugins need aie-plugin-host, which is not next to this executable "
                      "(or in ../libexec/aie); set AIE_PLUGIN_SCANNER to it");
  frame_capacity_ = std::max(frame_bytes, kMinFrameBytes);
  shm_size_ = kHeaderBytes + 2 * frame_capacity_;
  shm_fd_ = ::memfd_create("aie-frames", MFD_CLOEXEC);
  if (shm_fd_ < 0 || ::ftruncate(shm_fd_, static_cast<off_t>(shm_size_)) != 0)
    throw PluginError(std::string("isolated plugins: cannot make the shared frame memory: ") + std::strerror(errno));
  shm_ = ::mmap(nullptr, shm_size_, PROT_READ | PROT_WRITE, MAP_SHARED, shm_fd_, 0);
  if (shm_ == MAP_FAILED) {
    shm_ = nullptr;
    throw PluginError(std::string("isolated plugins: cannot map the shared frame memory: ") + std::strerror(errno));
  }
  new (shm_) ShmHeader{};
  int sv[2];
  if (::socketpair(AF_UNIX, SOCK_SEQPACKET | SOCK_CLOEXEC, 0, sv) != 0)
    throw PluginError(std::string("isolated plugins: socketpair: ") + std::strerror(errno));
  // Everything the child needs is made before fork: between fork and exec it only calls what is async-signal-safe.
  std::vector<std::string> args = {exe, "chain", std::to_string(sv[1]), std::to_string(shm_fd_),
                                   std::to_string(options_.run_id + static_cast<uint64_t>(starts_++)),
                                   options_.mission};
  for (const auto& p : options_.plugin_paths) args.push_back(p);
  std::vector<char*> argv;
  for (auto& a : args) argv.push_back(a.data());
  argv.push_back(nullptr);
  const int child_ctrl = sv[1], child_shm = shm_fd_;
  const pid_t pid = ::fork();
  if (pid < 0) {
    ::close(sv[0]);
    ::close(sv[1]);
    throw PluginError(std::string("isolated plugins: fork: ") + std::strerror(errno));
  }
  if (pid == 0) {
    ::setpgid(0, 0);  // Ctrl-C is the host's to handle; the child ends with it
    ::fcntl(child_ctrl, F_SETFD, 0);
    ::fcntl(child_shm, F_SETFD, 0);
    ::execv(argv[0], argv.data());
    ::_exit(127);
  }
  ::close(sv[1]);
  pid_ = pid;
  ctrl_ = sv[0];
  bool eof = false, timed_out = false;
  const std::string hello = receive(ctrl_, kStartTimeoutS, &eof, &timed_out);
  if (hello == "R") return;
  std::string why;
  if (!hello.empty() && hello[0] == 'E') {
    why = hello.substr(1);
    stop_child();
  } else {
    why = end_child_after_failure(timed_out, 0);
    const size_t on = why.find(" on frame 0");
    if (on != std::string::npos) why.replace(on, 11, " while the chain was created");
  }
  throw PluginError("isolated plugins: " + why);
}

std::string IsolatedChain::end_child_after_failure(bool timed_out, uint64_t index) {
  int status = 0;
  bool reaped = false;
  if (timed_out) syscall(SYS_tgkill, pid_, pid_, SIGUSR2);  // its main thread names the plugin it is in
  // Up to 1 s for the child to end on its own, then it is killed.
  for (int i = 0; i < 200 && !reaped; ++i) {
    reaped = ::waitpid(pid_, &status, WNOHANG) == pid_;
    if (!reaped) std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  if (!reaped) {
    ::kill(pid_, SIGKILL);
    ::waitpid(pid_, &status, 0);
  }
  pid_ = -1;
  const auto* h = static_cast<const ShmHeader*>(shm_);
  const bool named = h->culprit_set.load() && h->culprit[0] != '\0';
  const std::string plugin = named ? h->culprit : "unidentified";
  const std::string what = h->culprit_set.load() ? h->what : "";
  std::ostringstream o;
  o << (named ? "plugin '" + plugin + "'" : std::string("a plugin (unidentified)")) << ' ';
  if (timed_out || what == "time limit") {
    o << "took longer than the " << options_.frame_timeout_s << " s per-frame limit";
  } else if (what == "exit" || (WIFEXITED(status) && what.empty())) {
    o << "ended the plugin host with exit(" << (WIFEXITED(status) ? WEXITSTATUS(status) : -1) << ")";
  } else if (WIFSIGNALED(status)) {
    o << "crashed the plugin host (" << aie::host::signal_name(WTERMSIG(status)) << ")";
  } else {
    o << "ended the plugin host";
  }
  o << " on frame " << index;
  ++contained_[plugin];
  ++restarts_;  // at the next frame
  stop_child();
  return o.str();
}

aie::host::FrameEnhancement IsolatedChain::process(const cv::Mat& frame, uint64_t index, double timestamp) {
  const auto t0 = std::chrono::steady_clock::now();
  const cv::Mat bgr = aie::host::frame_as_bgr(frame, index);
  const size_t bytes = bgr.total() * 3;
  if (pid_ > 0 && bytes > frame_capacity_) stop_child();  // a larger frame: a larger region
  if (pid_ <= 0) {
    stop_child();
    start(bytes);
  }
  uint8_t* input = static_cast<uint8_t*>(shm_) + kHeaderBytes;
  cv::Mat shared_in(bgr.rows, bgr.cols, CV_8UC3, input);
  bgr.copyTo(shared_in);
  Request req{index, timestamp, bgr.rows, bgr.cols};
  std::string reply;
  bool eof = false, timed_out = false;
  if (send_all(ctrl_, std::string(reinterpret_cast<const char*>(&req), sizeof req))) {
    reply = receive(ctrl_, options_.frame_timeout_s, &eof, &timed_out);
  } else {
    eof = true;
  }
  if (eof || timed_out || reply.size() < sizeof(ResponseHead)) {
    const std::string why = end_child_after_failure(timed_out, index);
    if (options_.strict) throw PluginError("frame " + std::to_string(index) + ": " + why);
    aie::host::FrameEnhancement r;
    r.image = bgr;
    r.chain = "none";
    r.failed = true;
    r.error = why + "; the plugin host is restarted";
    r.total_ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
    return r;
  }
  ResponseHead head;
  std::memcpy(&head, reply.data(), sizeof head);
  Reader in{reply.data() + sizeof head, reply.data() + reply.size()};
  if (head.status != 0) throw PluginError("frame " + std::to_string(index) + ": " + std::string(in.p, in.end));
  aie::host::FrameEnhancement r;
  deserialize(in, r);
  if (head.image_is_input) {
    r.image = bgr;
  } else {
    const cv::Mat out(head.rows, head.cols, head.type, input + frame_capacity_);
    r.image = out.clone();
  }
  if (r.failed && options_.strict) throw PluginError("frame " + std::to_string(index) + ": " + r.error);
  return r;
}

}  // namespace aie::isolation
