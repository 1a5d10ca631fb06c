#include "dsrl/core/archive.h"

#include <fmt/format.h>

#include <fcntl.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>

namespace dsrl {

namespace {
constexpr std::size_t kMagicSize = 8;
constexpr std::size_t kHeaderSize = kMagicSize + sizeof(std::uint32_t) + sizeof(std::uint64_t);
}  // namespace

std::uint64_t checksum64(std::string_view bytes) {
  std::uint64_t h = 0xcbf29ce484222325ULL;
  std::size_t i = 0;
  for (; i + 8 <= bytes.size(); i += 8) {
    std::uint64_t w;
    std::memcpy(&w, bytes.data() + i, 8);
    h = (h ^ w) * 0x100000001b3ULL;
  }
  for (; i < bytes.size(); ++i) h = (h ^ static_cast<unsigned char>(bytes[i])) * 0x100000001b3ULL;
  return h;
}

void ArchiveWriter::put_rng(const Rng& rng) {
  for (auto word : rng.state().words) put(word);
  put<std::uint8_t>(rng.state().has_spare_normal ? 1 : 0);
  put(rng.state().spare_normal);
}

void ArchiveReader::fail(const char* field, const std::string& problem) const {
  throw ParseError(fmt::format("{}: field '{}' {}", source_, field, problem));
}

void ArchiveReader::take(void* out, std::size_t n, const char* field) {
  if (n > remaining()) fail(field, "is cut off (the file is truncated)");
  if (n > 0) std::memcpy(out, bytes_.data() + position_, n);
  position_ += n;
}

std::string ArchiveReader::get_string(const char* field, std::uint64_t max_size) {
  const auto n = get<std::uint64_t>(field);
  if (n > max_size || n > remaining())
    fail(field, fmt::format("claims {} bytes, more than the file holds", n));
  std::string out(bytes_.substr(position_, n));
  position_ += n;
  return out;
}

std::string_view ArchiveReader::get_archive(const char* field) {
  const auto n = get<std::uint64_t>(field);
  if (n > remaining()) fail(field, fmt::format("claims {} bytes, more than the file holds", n));
  std::string_view out = bytes_.substr(position_, n);
  position_ += n;
  return out;
}

void ArchiveReader::get_rng(Rng& rng, const char* field) {
  Rng::State s;
  for (auto& word : s.words) word = get<std::uint64_t>(field);
  const auto spare = get<std::uint8_t>(field);
  if (spare > 1) fail(field, "is not a generator state");
  s.has_spare_normal = spare == 1;
  s.spare_normal = get<double>(field);
  rng.set_state(s);
}

void ArchiveReader::expect_done() const {
  if (!done())
    throw ParseError(fmt::format("{}: {} unexpected bytes after the last field", source_,
                                 remaining()));
}

void write_file_atomically(const std::string& path, std::string_view text) {
  // One temporary per writer: two processes writing the same file never share one.
  static std::atomic<std::uint64_t> counter{0};
  const std::string tmp = fmt::format("{}.tmp-{}-{}", path, static_cast<long>(::getpid()), counter++);
  {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    if (!out) throw Error(fmt::format("{}: cannot write", tmp));
    out.write(text.data(), static_cast<std::streamsize>(text.size()));
    out.flush();
    if (!out) throw Error(fmt::format("{}: writing failed", tmp));
  }
  std::error_code ec;
  std::filesystem::rename(tmp, path, ec);
  if (ec) {
    std::filesystem::remove(tmp, ec);
    throw Error(fmt::format("{}: cannot replace ({})", path, ec.message()));
  }
}

std::string input_file_problem(const std::string& path, std::string_view what) {
  namespace fs = std::filesystem;
  std::error_code ignored;
  const fs::file_type type = fs::status(path, ignored).type();
  if (type == fs::file_type::not_found) return fmt::format("{} '{}' does not exist", what, path);
  if (type == fs::file_type::directory) return fmt::format("{} '{}' is a directory", what, path);
  // The open itself says why it fails (a stat error alone may be about a parent directory).
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd >= 0) {
    ::close(fd);
    return "";
  }
  const int error = errno;
  if (error == EACCES || error == EPERM) return fmt::format("{} '{}': permission denied", what, path);
  return fmt::format("{} '{}' cannot be read ({})", what, path, std::strerror(error));
}

std::string input_directory_problem(const std::string& path, std::string_view what) {
  namespace fs = std::filesystem;
  std::error_code ignored;
  const fs::file_type type = fs::status(path, ignored).type();
  if (type == fs::file_type::not_found) return fmt::format("{} '{}' does not exist", what, path);
  if (type != fs::file_type::directory && type != fs::file_type::none)
    return fmt::format("{} '{}' is not a directory", what, path);
  if (::access(path.c_str(), R_OK | X_OK) != 0) {
    const int error = errno;
    if (error == EACCES || error == EPERM) return fmt::format("{} '{}': permission denied", what, path);
    return fmt::format("{} '{}' cannot be read ({})", what, path, std::strerror(error));
  }
  return "";
}

std::string read_text_file(const std::string& path, std::string_view what) {
  if (std::string problem = input_file_problem(path, what); !problem.empty()) throw Error(problem);
  std::ifstream in(path, std::ios::binary);
  std::ostringstream ss;
  ss << in.rdbuf();
  if (!in || in.bad()) throw Error(fmt::format("{} '{}' cannot be read (a read error)", what, path));
  return ss.str();
}

void write_archive_file(const std::string& path, std::string_view magic, std::uint32_t version,
                        std::string_view payload) {
  DSRL_ASSERT(magic.size() == kMagicSize);
  std::string file;
  file.reserve(kHeaderSize + payload.size() + sizeof(std::uint64_t));
  file.append(magic);
  const std::uint64_t size = payload.size();
  const std::uint64_t checksum = checksum64(payload);
  file.append(reinterpret_cast<const char*>(&version), sizeof version);
  file.append(reinterpret_cast<const char*>(&size), sizeof size);
  file.append(payload);
  file.append(reinterpret_cast<const char*>(&checksum), sizeof checksum);
  write_file_atomically(path, file);
}

namespace {

std::string_view payload_of(std::string_view file, std::string_view magic, std::uint32_t oldest,
                            std::uint32_t version, const std::string& source,
                            std::uint32_t* found) {
  DSRL_ASSERT(magic.size() == kMagicSize && oldest <= version);
  if (file.size() < kHeaderSize + sizeof(std::uint64_t) || file.substr(0, kMagicSize) != magic)
    throw ParseError(fmt::format("{}: not a dsrl {} file", source, magic));
  std::uint32_t stored_version;
  std::uint64_t size;
  std::memcpy(&stored_version, file.data() + kMagicSize, sizeof stored_version);
  std::memcpy(&size, file.data() + kMagicSize + sizeof stored_version, sizeof size);
  if (stored_version < oldest || stored_version > version)
    throw ParseError(fmt::format(
        "{}: format version {}, this dsrl reads {} (written by another dsrl version; "
        "train the run again)",
        source, stored_version,
        oldest == version ? fmt::format("version {}", version)
                          : fmt::format("versions {} to {}", oldest, version)));
  if (found != nullptr) *found = stored_version;
  if (size != file.size() - kHeaderSize - sizeof(std::uint64_t))
    throw ParseError(fmt::format("{}: truncated or has trailing bytes", source));
  const std::string_view payload = file.substr(kHeaderSize, size);
  std::uint64_t checksum;
  std::memcpy(&checksum, file.data() + kHeaderSize + size, sizeof checksum);
  if (checksum != checksum64(payload))
    throw ParseError(fmt::format("{}: corrupt (checksum mismatch)", source));
  return payload;
}

}  // namespace

std::string_view archive_payload(std::string_view file, std::string_view magic,
                                 std::uint32_t version, const std::string& source) {
  return payload_of(file, magic, version, version, source, nullptr);
}

std::string read_archive_file(const std::string& path, std::string_view magic,
                              std::uint32_t version) {
  const std::string file = read_text_file(path);
  return std::string(payload_of(file, magic, version, version, path, nullptr));
}

std::string read_archive_file(const std::string& path, std::string_view magic,
                              std::uint32_t oldest, std::uint32_t version,
                              std::uint32_t* found) {
  const std::string file = read_text_file(path);
  return std::string(payload_of(file, magic, oldest, version, path, found));
}

}  // namespace dsrl
