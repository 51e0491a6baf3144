#include "delaunay.h"

#include <fcntl.h>
#include <malloc.h>
#include <poll.h>
#include <signal.h>
#include <sys/mman.h>
#include <sys/prctl.h>
#include <sys/resource.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <mutex>
#include <new>
#include <string>
#include <unordered_map>
#include <vector>

#include "geometry.h"
#include "tetgen.h"

namespace hexsort {
namespace {

// Child → parent wire format: a header, then the raw arrays.
struct WireHeader {
  std::int32_t status;  // 0 ok, else TetGen's error code
  std::int32_t num_points;
  std::int32_t num_tets;
};

// Writes all of `data`; on a socket (`socket`) a gone peer is an error, not SIGPIPE.
bool write_all(int fd, const void* data, std::size_t bytes, bool socket = false) {
  const char* p = static_cast<const char*>(data);
  while (bytes > 0) {
    ssize_t n = socket ? ::send(fd, p, bytes, MSG_NOSIGNAL) : ::write(fd, p, bytes);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) return false;
    p += n;
    bytes -= static_cast<std::size_t>(n);
  }
  return true;
}

// The memory the child may use: the option, or three quarters of the machine.
std::size_t memory_limit(const DelaunayOptions& options) {
  std::size_t limit = options.memory_limit_bytes;
  if (limit == 0) {
    long pages = sysconf(_SC_PHYS_PAGES), page = sysconf(_SC_PAGE_SIZE);
    if (pages > 0 && page > 0) limit = static_cast<std::size_t>(pages) * page / 4 * 3;
  }
  return limit;
}

// TetGen builds its mesh in many small pools, and every 4 KB page of a fresh
// heap costs a fault (on rocker, in a VM, over a tenth of the run's samples).
// So the child grows its heap once, by more than TetGen will likely need, asks
// for transparent huge pages there (madvise: Debian's default mode) and never
// trims it: a fault then maps 2 MB. Where huge pages are off, nothing changes.
// (Not in the sanitizer build, whose allocator takes no such settings.)
[[maybe_unused]] void back_heap_with_huge_pages(const SurfaceMesh& surface, std::size_t limit) {
  std::size_t bytes = (64u << 20) + 4096 * surface.triangles.size();
  if (limit > 0) bytes = std::min(bytes, limit / 4);
  mallopt(M_MMAP_THRESHOLD, 1 << 30);  // the block below from the heap, not its own map
  mallopt(M_TRIM_THRESHOLD, -1);       // and the heap keeps it once freed
  void* start = sbrk(0);
  void* block = std::malloc(bytes);
  void* end = sbrk(0);
  if (block && start != reinterpret_cast<void*>(-1) && end > start) {
    const std::uintptr_t huge = 2u << 20;
    const auto lo = (reinterpret_cast<std::uintptr_t>(start) + huge - 1) / huge * huge;
    const auto hi = reinterpret_cast<std::uintptr_t>(end) / huge * huge;
    if (hi > lo) madvise(reinterpret_cast<void*>(lo), hi - lo, MADV_HUGEPAGE);
  }
  std::free(block);
}

[[noreturn]] void run_child(int fd, const SurfaceMesh& surface, const DelaunayOptions& options) {
  // A crash in TetGen ends the child by its signal, the same in every build:
  // default handlers (no sanitizer report for the uninstrumented library, none
  // of the parent's clean-up handlers) and no core file.
  for (int sig : {SIGSEGV, SIGBUS, SIGFPE, SIGILL, SIGINT, SIGTERM, SIGHUP}) signal(sig, SIG_DFL);
  // TetGen prints its errors and its failed asserts itself, on the output the
  // user reads the summary from (a local tetrahedralization that fails is
  // redone whole and the run goes on): its own words go nowhere; the parent
  // reports the failure from the exit status and the thrown code.
  if (const int null = ::open("/dev/null", O_WRONLY); null >= 0) {
    ::dup2(null, STDOUT_FILENO);
    ::dup2(null, STDERR_FILENO);
    ::close(null);
  }
  rlimit no_core{0, 0};
  setrlimit(RLIMIT_CORE, &no_core);
#ifndef HEXSORT_SANITIZE
  // Address-space limits and AddressSanitizer's shadow memory do not mix; the
  // parent watches the child's resident size as well, which covers that build.
  const std::size_t limit = memory_limit(options);
  if (limit > 0) {
    rlimit rl{limit, limit};
    setrlimit(RLIMIT_AS, &rl);
  }
  if (options.huge_pages) back_heap_with_huge_pages(surface, limit);
#endif
  WireHeader header{0, 0, 0};
  tetgenio in, out;
  try {
    in.firstnumber = 0;
    in.numberofpoints = static_cast<int>(surface.vertices.size());
    in.pointlist = new REAL[3 * surface.vertices.size()];
    for (std::size_t i = 0; i < surface.vertices.size(); ++i)
      for (int k = 0; k < 3; ++k) in.pointlist[3 * i + k] = surface.vertices[i][k];
    in.numberoffacets = static_cast<int>(surface.triangles.size());
    in.facetlist = new tetgenio::facet[surface.triangles.size()];
    for (std::size_t f = 0; f < surface.triangles.size(); ++f) {
      tetgenio::facet& facet = in.facetlist[f];
      tetgenio::init(&facet);
      facet.numberofpolygons = 1;
      facet.polygonlist = new tetgenio::polygon[1];
      tetgenio::init(&facet.polygonlist[0]);
      facet.polygonlist[0].numberofvertices = 3;
      facet.polygonlist[0].vertexlist = new int[3];
      for (int k = 0; k < 3; ++k) facet.polygonlist[0].vertexlist[k] = surface.triangles[f][k];
    }
    std::string switches = options.switches;
    tetrahedralize(switches.data(), &in, &out);
  } catch (int code) {
    header.status = code == 0 ? -1 : code;
  } catch (const std::bad_alloc&) {
    header.status = 1;  // TetGen's own out-of-memory code
  } catch (...) {
    header.status = -2;
  }
  if (header.status == 0) {
    header.num_points = out.numberofpoints;
    header.num_tets = out.numberoftetrahedra;
  }
  bool ok = write_all(fd, &header, sizeof header);
  if (ok && header.status == 0) {
    ok = write_all(fd, out.pointlist, sizeof(REAL) * 3 * out.numberofpoints) &&
         write_all(fd, out.tetrahedronlist, sizeof(int) * 4 * out.numberoftetrahedra) &&
         write_all(fd, out.neighborlist, sizeof(int) * 4 * out.numberoftetrahedra);
  }
  ::close(fd);
  _exit(ok ? 0 : 5);  // skip destructors and atexit handlers of the parent's state
}

bool read_all(int fd, void* data, std::size_t bytes) {
  char* p = static_cast<char*>(data);
  while (bytes > 0) {
    ssize_t n = ::read(fd, p, bytes);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) return false;
    p += n;
    bytes -= static_cast<std::size_t>(n);
  }
  return true;
}

bool send_all(int fd, const void* data, std::size_t bytes) {
  return write_all(fd, data, bytes, true);
}

// The largest resident size of a TetGen child so far (bytes).
std::size_t g_child_peak_rss = 0;

void note_child_peak_rss(long max_rss_kb) {
  g_child_peak_rss = std::max(g_child_peak_rss, static_cast<std::size_t>(max_rss_kb) * 1024);
}

// What the spawner is asked for: a run of run_child, its result on the file
// descriptor that comes with the message (SCM_RIGHTS).
struct SpawnRequest {
  std::uint32_t num_vertices, num_triangles, switches_length;
  std::uint8_t huge_pages;
  std::uint64_t memory_limit_bytes;
};
// A SpawnRequest with room for one file descriptor, as sendmsg and recvmsg take it.
struct RequestMessage {
  SpawnRequest request{};
  iovec io{};
  alignas(cmsghdr) char control[CMSG_SPACE(sizeof(int))] = {};
  msghdr header{};

  RequestMessage() {
    io = {&request, sizeof request};
    header.msg_iov = &io;
    header.msg_iovlen = 1;
    header.msg_control = control;
    header.msg_controllen = sizeof control;
  }
  RequestMessage(const RequestMessage&) = delete;  // `header` points into it
  RequestMessage& operator=(const RequestMessage&) = delete;
};
struct SpawnReply {  // once the child is forked, and again once it has ended
  std::int64_t pid;
  std::int32_t wait_status;
  std::int64_t max_rss_kb;
};

// Forks TetGen's children for the analysis. A fork marks every page of the
// forking process copy-on-write, and each first write afterwards costs it a
// fault: on rocker, in a VM, 14 µs each, some 250,000 of them over the
// repair's 26 tetrahedralizations (more than 2 s). So the analysis forks once,
// this small process, early (prefork_tetgen), and it forks the children. It
// serves one request at a time on a socket and ends when the socket closes.
class Spawner {
 public:
  static Spawner& instance() {
    static Spawner spawner;
    return spawner;
  }

  // Forks the spawner unless it runs already; false when that fails.
  bool ensure_started() {
    if (socket_ >= 0 && owner_ != getpid()) {
      // A forked copy of the process that started it: that spawner is not ours.
      ::close(socket_);
      socket_ = -1;
      pid_ = -1;
    }
    if (socket_ >= 0) return true;
    int sv[2];
    if (socketpair(AF_UNIX, SOCK_STREAM | SOCK_CLOEXEC, 0, sv) != 0) return false;
    const pid_t parent = getpid();
    const pid_t pid = fork();
    if (pid < 0) {
      ::close(sv[0]);
      ::close(sv[1]);
      return false;
    }
    if (pid == 0) {
      ::close(sv[0]);
      serve(sv[1], parent);
    }
    ::close(sv[1]);
    socket_ = sv[0];
    pid_ = pid;
    owner_ = parent;
    return true;
  }

  // Starts run_child(result_fd, surface, options) in a child of the spawner;
  // its pid, or -1 when the spawner is gone (it is then forgotten).
  pid_t start(const SurfaceMesh& surface, const DelaunayOptions& options, int result_fd) {
    if (!ensure_started()) return -1;
    const std::string switches = options.switches;
    RequestMessage message;
    message.request = {static_cast<std::uint32_t>(surface.vertices.size()),
                       static_cast<std::uint32_t>(surface.triangles.size()),
                       static_cast<std::uint32_t>(switches.size()),
                       static_cast<std::uint8_t>(options.huge_pages ? 1 : 0),
                       static_cast<std::uint64_t>(options.memory_limit_bytes)};
    cmsghdr* c = CMSG_FIRSTHDR(&message.header);
    c->cmsg_level = SOL_SOCKET;
    c->cmsg_type = SCM_RIGHTS;
    c->cmsg_len = CMSG_LEN(sizeof(int));
    std::memcpy(CMSG_DATA(c), &result_fd, sizeof(int));
    ssize_t n;
    while ((n = sendmsg(socket_, &message.header, MSG_NOSIGNAL)) < 0 && errno == EINTR) {
    }
    SpawnReply reply{};
    if (n != static_cast<ssize_t>(sizeof(SpawnRequest)) ||
        !send_all(socket_, switches.data(), switches.size()) ||
        !send_all(socket_, surface.vertices.data(), surface.vertices.size() * sizeof(Vec3)) ||
        !send_all(socket_, surface.triangles.data(), surface.triangles.size() * sizeof(Tri)) ||
        !read_all(socket_, &reply, sizeof reply) || reply.pid <= 0) {
      forget();
      return -1;
    }
    return static_cast<pid_t>(reply.pid);
  }

  pid_t pid() const { return socket_ >= 0 && owner_ == getpid() ? pid_ : -1; }

  // The wait status of the child `start` returned, once it has ended.
  bool wait(int* wait_status) {
    SpawnReply reply{};
    if (!read_all(socket_, &reply, sizeof reply)) {
      forget();
      return false;
    }
    *wait_status = reply.wait_status;
    note_child_peak_rss(static_cast<long>(reply.max_rss_kb));
    return true;
  }

 private:
  Spawner() = default;

  void forget() {
    if (socket_ >= 0) ::close(socket_);
    socket_ = -1;
    if (pid_ > 0) {
      kill(pid_, SIGKILL);
      while (waitpid(pid_, nullptr, 0) < 0 && errno == EINTR) {
      }
    }
    pid_ = -1;
  }

  [[noreturn]] static void serve(int sock, pid_t parent) {
    // Ends with the analysis, whichever way it ends; the parent's handlers
    // (clean-up of its outputs) are not this process's.
    prctl(PR_SET_PDEATHSIG, SIGKILL);
    if (getppid() != parent) _exit(0);
    // Nothing of the parent's held open here (a pipe's write end kept by this
    // process would never let its reader see the end); stdio stays.
    if (sock > 3) close_range(3, static_cast<unsigned>(sock) - 1, 0);
    close_range(static_cast<unsigned>(sock) + 1, ~0u, 0);
    for (int sig : {SIGINT, SIGTERM, SIGHUP}) signal(sig, SIG_DFL);
    signal(SIGPIPE, SIG_IGN);
    for (;;) {
      RequestMessage message;
      const SpawnRequest& request = message.request;
      ssize_t n;
      while ((n = recvmsg(sock, &message.header, MSG_WAITALL)) < 0 && errno == EINTR) {
      }
      const cmsghdr* c = CMSG_FIRSTHDR(&message.header);
      if (n != static_cast<ssize_t>(sizeof request) || !c || c->cmsg_type != SCM_RIGHTS) _exit(0);
      int fd = -1;
      std::memcpy(&fd, CMSG_DATA(c), sizeof(int));
      std::string switches(request.switches_length, '\0');
      SurfaceMesh surface;
      surface.vertices.resize(request.num_vertices);
      surface.triangles.resize(request.num_triangles);
      if (!read_all(sock, switches.data(), switches.size()) ||
          !read_all(sock, surface.vertices.data(), surface.vertices.size() * sizeof(Vec3)) ||
          !read_all(sock, surface.triangles.data(), surface.triangles.size() * sizeof(Tri)))
        _exit(0);
      DelaunayOptions options;
      options.switches = switches.c_str();
      options.huge_pages = request.huge_pages != 0;
      options.memory_limit_bytes = static_cast<std::size_t>(request.memory_limit_bytes);
      const pid_t pid = fork();
      if (pid == 0) {
        ::close(sock);
        prctl(PR_SET_PDEATHSIG, SIGKILL);
        run_child(fd, surface, options);
      }
      ::close(fd);
      SpawnReply reply{pid > 0 ? pid : -1, 0, 0};
      if (!send_all(sock, &reply, sizeof reply)) _exit(0);
      if (pid < 0) continue;
      int wstatus = 0;
      rusage usage{};
      while (wait4(pid, &wstatus, 0, &usage) < 0 && errno == EINTR) {
      }
      reply.wait_status = wstatus;
      reply.max_rss_kb = usage.ru_maxrss;
      if (!send_all(sock, &reply, sizeof reply)) _exit(0);
    }
  }

  int socket_ = -1;
  pid_t pid_ = -1;    // the spawner
  pid_t owner_ = -1;  // the process that forked it
};

std::mutex g_spawn_mutex;  // one TetGen run at a time through the spawner

// The start of the message of a run stopped at its time limit (tetgen_timed_out).
constexpr const char* kTimedOut = "tetrahedralization timed out after ";

// "12 s", "0.5 s", "1 MB": short numbers for messages.
std::string amount(double value, const char* unit) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%g %s", value, unit);
  return buf;
}

std::string megabytes(std::size_t bytes) { return amount(static_cast<double>(bytes) / (1 << 20), "MB"); }

// Resident size of process `pid` in bytes, 0 when unknown.
std::size_t resident_bytes(pid_t pid) {
  char path[64];
  std::snprintf(path, sizeof path, "/proc/%d/statm", static_cast<int>(pid));
  FILE* f = std::fopen(path, "r");
  if (!f) return 0;
  unsigned long size = 0, resident = 0;
  const int n = std::fscanf(f, "%lu %lu", &size, &resident);
  std::fclose(f);
  const long page = sysconf(_SC_PAGE_SIZE);
  return n == 2 && page > 0 ? static_cast<std::size_t>(resident) * static_cast<std::size_t>(page) : 0;
}

std::string tetgen_error(int code, const DelaunayOptions& options) {
  switch (code) {
    case 1: return "TetGen ran out of memory (memory limit of " + megabytes(memory_limit(options)) + ")";
    case 2: return "TetGen hit an internal error";
    case 3: return "TetGen found a self-intersection in the surface";
    case 4: return "TetGen found a very small input feature (below its tolerance)";
    case 5: return "TetGen found two very close input facets";
    case 10: return "TetGen found an input error";
    default: return "TetGen failed with code " + std::to_string(code);
  }
}

// Removes the tets on the outer side of an input triangle (cavities TetGen
// filled) and gives every kept tet a positive orientation.
Status keep_inside(const SurfaceMesh& surface, TetMesh& mesh) {
  const std::size_t nt = mesh.tets.size();
  std::unordered_map<FaceKey, int, FaceKeyHash> input_faces;
  input_faces.reserve(surface.triangles.size() * 2);
  for (std::size_t f = 0; f < surface.triangles.size(); ++f)
    input_faces.emplace(face_key(surface.triangles[f]), static_cast<int>(f));

  // Regions: tets connected across faces that are not input triangles.
  std::vector<int> region(nt, -1);
  std::vector<char> inside;
  std::vector<int> stack;
  for (std::size_t seed = 0; seed < nt; ++seed) {
    if (region[seed] >= 0) continue;
    int r = static_cast<int>(inside.size());
    inside.push_back(-1);
    region[seed] = r;
    stack.assign(1, static_cast<int>(seed));
    while (!stack.empty()) {
      int t = stack.back();
      stack.pop_back();
      for (int i = 0; i < 4; ++i) {
        Tri f = tet_face(mesh.tets[t], i);
        auto it = input_faces.find(face_key(f));
        if (it != input_faces.end()) {
          if (inside[r] < 0) {
            // The tet is inside when its opposite vertex is below the outward triangle.
            const Tri& tri = surface.triangles[it->second];
            double o = orient3d(mesh.vertices[tri[0]], mesh.vertices[tri[1]], mesh.vertices[tri[2]],
                                mesh.vertices[mesh.tets[t][i]]);
            inside[r] = o < 0 ? 1 : 0;
          }
          continue;
        }
        int n = mesh.neighbours[t][i];
        if (n >= 0 && region[n] < 0) {
          region[n] = r;
          stack.push_back(n);
        }
      }
    }
  }
  std::vector<int> new_index(nt, -1);
  std::vector<Tet> tets, neighbours;
  for (std::size_t t = 0; t < nt; ++t) {
    if (inside[region[t]] == 1) {
      new_index[t] = static_cast<int>(tets.size());
      tets.push_back(mesh.tets[t]);
      neighbours.push_back(mesh.neighbours[t]);
    }
  }
  if (tets.empty()) return Status::BadInput("the tetrahedralization has no tet inside the surface");
  for (std::size_t t = 0; t < tets.size(); ++t) {
    for (int i = 0; i < 4; ++i) {
      int& n = neighbours[t][i];
      n = n >= 0 ? new_index[n] : -1;
    }
    const Vec3* p[4];
    for (int i = 0; i < 4; ++i) p[i] = &mesh.vertices[tets[t][i]];
    if (orient3d(*p[0], *p[1], *p[2], *p[3]) < 0) {
      std::swap(tets[t][0], tets[t][1]);
      std::swap(neighbours[t][0], neighbours[t][1]);
    }
  }
  // Every input triangle must now bound exactly one tet.
  std::size_t surface_faces = 0;
  for (std::size_t t = 0; t < tets.size(); ++t)
    for (int i = 0; i < 4; ++i) surface_faces += neighbours[t][i] < 0;
  if (surface_faces != surface.triangles.size())
    return Status::Internal("tetrahedralization has " + std::to_string(surface_faces) +
                            " boundary faces for " + std::to_string(surface.triangles.size()) +
                            " input triangles (boundary not recovered)");
  mesh.tets = std::move(tets);
  mesh.neighbours = std::move(neighbours);
  return Status::Ok();
}

}  // namespace

bool prefork_tetgen() {
  std::lock_guard<std::mutex> lock(g_spawn_mutex);
  return Spawner::instance().ensure_started();
}

int tetgen_spawner_pid() {
  std::lock_guard<std::mutex> lock(g_spawn_mutex);
  return Spawner::instance().pid();
}

std::size_t tetgen_peak_rss_bytes() {
  std::lock_guard<std::mutex> lock(g_spawn_mutex);
  return g_child_peak_rss;
}

std::string tetgen_switches(const DelaunayOptions& options) {
  std::string switches = options.switches;
  if (!options.tetgen_optimization) switches += "O0";
  return switches;
}

bool tetgen_timed_out(const Status& status) {
  return status.code() == ErrorCode::kBadInput && status.message().starts_with(kTimedOut);
}

Result<TetMesh> constrained_delaunay(const SurfaceMesh& surface, const DelaunayOptions& given) {
  if (surface.triangles.empty()) return Status::BadInput("surface has no triangles");
  // The child, the spawner's or this process's, runs options.switches as given.
  const std::string switches = tetgen_switches(given);
  DelaunayOptions options = given;
  options.switches = switches.c_str();
  std::unique_lock<std::mutex> lock(g_spawn_mutex);
  Spawner::instance().ensure_started();  // before the pipe: it must not inherit it
  int fds[2];
  if (pipe2(fds, O_CLOEXEC) != 0)
    return Status::Internal(std::string("pipe: ") + std::strerror(errno));
  // A child of the spawner, or where it cannot run, of this process.
  pid_t pid = Spawner::instance().start(surface, options, fds[1]);
  const bool spawned = pid > 0;
  if (!spawned) {
    pid = fork();
    if (pid < 0) {
      ::close(fds[0]);
      ::close(fds[1]);
      return Status::Internal(std::string("fork: ") + std::strerror(errno));
    }
    if (pid == 0) {
      ::close(fds[0]);
      run_child(fds[1], surface, options);
    }
  }
  ::close(fds[1]);

  // Read everything the child sends, within the time limit, watching its
  // resident size (the only memory limit of a sanitizer build, where the
  // address-space limit cannot be used).
  std::vector<char> bytes;
  // Capped at a day: a larger time_point would overflow the clock's integer.
  const double seconds = options.time_limit_seconds > 0 ? std::min(options.time_limit_seconds, 86400.0) : 0.0;
  const auto deadline = std::chrono::steady_clock::now() +
                        std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                            std::chrono::duration<double>(seconds));
  const std::size_t limit = memory_limit(options);
  bool timed_out = false, over_memory = false;
  char buffer[1 << 16];
  for (;;) {
    auto left = std::chrono::duration_cast<std::chrono::milliseconds>(
                    deadline - std::chrono::steady_clock::now())
                    .count();
    if (left <= 0) {
      timed_out = true;
      break;
    }
    if (limit > 0 && resident_bytes(pid) > limit) {
      over_memory = true;
      break;
    }
    pollfd pfd{fds[0], POLLIN, 0};
    int r = poll(&pfd, 1, static_cast<int>(std::min<long long>(left, 100)));
    if (r < 0 && errno == EINTR) continue;
    if (r == 0) continue;
    ssize_t n = ::read(fds[0], buffer, sizeof buffer);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) break;
    bytes.insert(bytes.end(), buffer, buffer + n);
  }
  ::close(fds[0]);
  if (timed_out || over_memory) kill(pid, SIGKILL);
  int wstatus = 0;
  if (spawned) {
    if (!Spawner::instance().wait(&wstatus))
      return Status::Internal("TetGen's spawning process ended during a run");
  } else {
    rusage usage{};
    while (wait4(pid, &wstatus, 0, &usage) < 0 && errno == EINTR) {
    }
    note_child_peak_rss(usage.ru_maxrss);
  }
  lock.unlock();
  if (timed_out) return Status::BadInput(std::string(kTimedOut) + amount(seconds, "s"));
  if (over_memory)
    return Status::BadInput("TetGen exceeded the memory limit of " + megabytes(limit) + " and was stopped");
  if (WIFSIGNALED(wstatus)) {
    int sig = WTERMSIG(wstatus);
    return Status::Internal(std::string("TetGen crashed (signal ") + std::to_string(sig) + ", " +
                            strsignal(sig) + "); the surface is probably not a valid solid");
  }
  WireHeader header{};
  if (bytes.size() < sizeof header)
    return Status::Internal("TetGen's process ended without a result (exit status " +
                            std::to_string(WEXITSTATUS(wstatus)) + ")");
  std::memcpy(&header, bytes.data(), sizeof header);
  if (header.status != 0) return Status::BadInput(tetgen_error(header.status, options));
  const std::size_t np = static_cast<std::size_t>(header.num_points);
  const std::size_t nt = static_cast<std::size_t>(header.num_tets);
  const std::size_t need = sizeof header + np * 3 * sizeof(REAL) + nt * 8 * sizeof(int);
  if (bytes.size() != need || np < surface.vertices.size())
    return Status::Internal("TetGen's result is truncated or malformed");

  TetMesh mesh;
  mesh.input_vertices = static_cast<int>(surface.vertices.size());
  mesh.vertices.resize(np);
  const char* p = bytes.data() + sizeof header;
  std::memcpy(mesh.vertices.data(), p, np * 3 * sizeof(REAL));
  p += np * 3 * sizeof(REAL);
  mesh.tets.resize(nt);
  std::memcpy(mesh.tets.data(), p, nt * 4 * sizeof(int));
  p += nt * 4 * sizeof(int);
  mesh.neighbours.resize(nt);
  std::memcpy(mesh.neighbours.data(), p, nt * 4 * sizeof(int));
  for (std::size_t i = 0; i < surface.vertices.size(); ++i)
    if (mesh.vertices[i] != surface.vertices[i])
      return Status::Internal("TetGen moved input vertex " + std::to_string(i));
  for (const Tet& t : mesh.tets)
    for (int v : t)
      if (v < 0 || static_cast<std::size_t>(v) >= np)
        return Status::Internal("TetGen returned a tet with a vertex out of range");
  for (const Tet& n : mesh.neighbours)
    for (int v : n)
      if (v < -1 || static_cast<std::size_t>(v + 1) > nt)
        return Status::Internal("TetGen returned a neighbour out of range");
  Status s = keep_inside(surface, mesh);
  if (!s.ok()) return s;
  return mesh;
}

}  // namespace hexsort
