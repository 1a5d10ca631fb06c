#include "dsrl/core/output_directory.h"

#include <fcntl.h>
#include <fmt/format.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <thread>
#include <utility>

#include "dsrl/core/error.h"

namespace dsrl {

namespace fs = std::filesystem;

namespace {

constexpr auto kPoll = std::chrono::milliseconds(100);

// The lock on `fd` if it is free and `path` still names the file `fd` is open on.
enum class Attempt { ours, held, stale };

Attempt lock_once(int fd, const std::string& path) {
  if (::flock(fd, LOCK_EX | LOCK_NB) != 0) {
    if (errno == EWOULDBLOCK || errno == EINTR) return Attempt::held;
    throw Error(fmt::format("{}: flock failed ({})", path, std::strerror(errno)));
  }
  struct stat by_fd {}, by_path {};
  if (::fstat(fd, &by_fd) != 0 || ::stat(path.c_str(), &by_path) != 0 ||
      by_fd.st_dev != by_path.st_dev || by_fd.st_ino != by_path.st_ino)
    return Attempt::stale;  // the directory was replaced between open and flock
  return Attempt::ours;
}

int open_lock_file(const std::string& path) {
  const int fd = ::open(path.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
  if (fd < 0)
    throw Error(fmt::format("{}: cannot open the lock file ({})", path, std::strerror(errno)));
  return fd;
}

void write_pid(int fd) {
  const std::string text = fmt::format("{}\n", static_cast<long>(::getpid()));
  // The pid is for messages only: a failure to write it leaves the lock valid.
  if (::ftruncate(fd, 0) == 0) {
    [[maybe_unused]] const ssize_t n = ::pwrite(fd, text.data(), text.size(), 0);
  }
}

}  // namespace

FileLock::FileLock(FileLock&& other) noexcept : fd_(other.fd_), path_(std::move(other.path_)) {
  other.fd_ = -1;
}

FileLock& FileLock::operator=(FileLock&& other) noexcept {
  if (this != &other) {
    if (fd_ >= 0) ::close(fd_);
    fd_ = other.fd_;
    path_ = std::move(other.path_);
    other.fd_ = -1;
  }
  return *this;
}

FileLock::~FileLock() {
  if (fd_ >= 0) ::close(fd_);
}

std::optional<FileLock> FileLock::try_acquire(const std::string& path,
                                              std::chrono::milliseconds patience) {
  const auto deadline = std::chrono::steady_clock::now() + patience;
  while (true) {
    const int fd = open_lock_file(path);
    Attempt a;
    try {
      a = lock_once(fd, path);
    } catch (...) {
      ::close(fd);
      throw;
    }
    if (a == Attempt::ours) {
      write_pid(fd);
      return FileLock(fd, path);
    }
    ::close(fd);
    if (a == Attempt::stale) continue;
    if (std::chrono::steady_clock::now() >= deadline) return std::nullopt;
    std::this_thread::sleep_for(kPoll);
  }
}

std::optional<FileLock> FileLock::acquire(const std::string& path,
                                          const std::function<bool()>& give_up) {
  while (true) {
    if (std::optional<FileLock> lock = try_acquire(path)) return lock;
    if (give_up && give_up()) return std::nullopt;
    std::this_thread::sleep_for(2 * kPoll);
  }
}

bool FileLock::is_held(const std::string& path) {
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) return false;
  const bool held = ::flock(fd, LOCK_SH | LOCK_NB) != 0 && errno == EWOULDBLOCK;
  ::close(fd);  // releases the shared lock, if taken
  return held;
}

std::optional<long> FileLock::holder(const std::string& path) {
  // The holder writes its pid just after taking the lock: give it a moment.
  for (int attempt = 0; attempt < 5; ++attempt) {
    if (std::FILE* f = std::fopen(path.c_str(), "r")) {
      long pid = 0;
      const bool read = std::fscanf(f, "%ld", &pid) == 1 && pid > 0;
      std::fclose(f);
      if (read) return pid;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  return std::nullopt;
}

std::string lock_holder_text(const std::string& lock_path) {
  const std::optional<long> pid = FileLock::holder(lock_path);
  return pid ? fmt::format("process {}", *pid) : std::string("another process");
}

// ---- OutputDirectory -----------------------------------------------------------------------------

namespace {

std::string lock_path_in(const std::string& dir) {
  return (fs::path(dir) / OutputDirectory::kLockName).string();
}

void make_directory(const std::string& path, std::string_view what) {
  std::error_code ec;
  fs::create_directories(path, ec);
  if (ec || !fs::is_directory(path))
    throw Error(fmt::format("{}: cannot create the directory {} ({})", what, path,
                            ec ? ec.message() : "a file is in the way"));
}

// Exchanges two directories in one step; false if the file system cannot.
bool exchange_directories(const std::string& a, const std::string& b) {
  if (::renameat2(AT_FDCWD, a.c_str(), AT_FDCWD, b.c_str(), RENAME_EXCHANGE) == 0) return true;
  if (errno == EINVAL || errno == ENOSYS || errno == ENOTSUP) return false;
  throw Error(fmt::format("cannot swap {} into place of {} ({})", a, b, std::strerror(errno)));
}

}  // namespace

OutputDirectory OutputDirectory::open(const std::string& path, EarlierOutput earlier,
                                      const std::function<bool(const std::string&)>& holds_output,
                                      std::string_view what, const std::string& refusal) {
  require(!path.empty(), "{}: no output directory given", what);
  make_directory(path, what);
  const std::string lock_path = lock_path_in(path);
  std::optional<FileLock> lock = FileLock::try_acquire(lock_path);
  if (!lock)
    throw Error(fmt::format("{}: {} is in use by {} (it holds {}); wait for it to end or stop it",
                            what, path, lock_holder_text(lock_path), lock_path));
  OutputDirectory out(path, std::move(*lock));
  // Checked under the lock: a writer that held it a moment ago may have left output.
  if (!holds_output(path)) return out;
  if (earlier == EarlierOutput::refuse) throw Error(refusal);
  if (earlier == EarlierOutput::keep) return out;
  fs::path base = fs::path(path).lexically_normal();
  if (base.filename().empty()) base = base.parent_path();
  const std::string staging = fmt::format("{}.dsrl-replace-{}", base.string(), ::getpid());
  std::error_code ec;
  fs::remove_all(staging, ec);  // left by a crashed process that had this pid
  make_directory(staging, what);
  out.staging_ = staging;
  out.staging_lock_ = FileLock::try_acquire(lock_path_in(staging));
  DSRL_ASSERT(out.staging_lock_.has_value());
  return out;
}

bool OutputDirectory::holds_files(const std::string& dir) {
  std::error_code ec;
  for (const fs::directory_entry& e : fs::directory_iterator(dir, ec))
    if (e.path().filename() != kLockName) return true;
  return false;
}

OutputDirectory::OutputDirectory(OutputDirectory&& other) noexcept
    : path_(std::move(other.path_)),
      staging_(std::exchange(other.staging_, std::string())),
      lock_(std::move(other.lock_)),
      staging_lock_(std::move(other.staging_lock_)) {
  other.staging_lock_.reset();
}

OutputDirectory::~OutputDirectory() {
  if (staging_.empty()) return;
  std::error_code ignored;
  fs::remove_all(staging_, ignored);
}

void OutputDirectory::commit() {
  if (staging_.empty()) return;
  if (!exchange_directories(staging_, path_)) {
    // Two renames: a crash between them leaves the old directory at ASIDE and none at path_.
    const std::string aside = staging_ + "-old";
    std::error_code ec;
    fs::rename(path_, aside, ec);
    if (ec) throw Error(fmt::format("cannot move {} aside ({})", path_, ec.message()));
    fs::rename(staging_, path_, ec);
    if (ec) {
      fs::rename(aside, path_, ec);
      throw Error(fmt::format("cannot move {} into place of {}", staging_, path_));
    }
    fs::rename(aside, staging_, ec);
  }
  // The staging path now holds the old content, and both locks are still ours: the old one is
  // released only after its directory is gone, and a process that opened it meanwhile finds, after
  // taking it, that the path names another file and tries the new one.
  std::swap(lock_, *staging_lock_);
  std::error_code ignored;
  fs::remove_all(staging_, ignored);
  staging_.clear();
  staging_lock_.reset();
}

}  // namespace dsrl
