#pragma once
// Binary archives: what checkpoints and policy files are made of.
//
// An ArchiveWriter appends values to a byte string; an ArchiveReader reads them back in the same
// order and throws ParseError (naming the file and the field) on anything malformed, so that a
// corrupt or foreign file never crashes a reader or yields garbage. Arrays carry their length and
// are checked against what the reader expects. Files are framed by write_archive_file (magic,
// format version, payload size, FNV-1a checksum) and written atomically (a temporary file renamed),
// so an interrupted writer leaves the previous file intact.

#include <cstdint>
#include <cstring>
#include <span>
#include <string>
#include <string_view>
#include <type_traits>
#include <vector>

#include "dsrl/core/error.h"
#include "dsrl/core/random.h"

namespace dsrl {

class ArchiveWriter {
 public:
  template <class T>
    requires std::is_trivially_copyable_v<T>
  void put(const T& value) {
    bytes_.append(reinterpret_cast<const char*>(&value), sizeof(T));
  }
  /// Writes the length, then the values.
  template <class T>
    requires std::is_trivially_copyable_v<T>
  void put_array(const T* values, std::size_t n) {
    put<std::uint64_t>(n);
    bytes_.append(reinterpret_cast<const char*>(values), n * sizeof(T));
  }
  template <class T>
    requires std::is_trivially_copyable_v<T>
  void put_array(std::span<const T> values) {
    put_array(values.data(), values.size());
  }
  template <class T>
    requires std::is_trivially_copyable_v<T>
  void put_array(const std::vector<T>& values) {
    put_array(values.data(), values.size());
  }
  void put_string(std::string_view text) { put_array(text.data(), text.size()); }
  void put_rng(const Rng& rng);
  /// A nested archive, as a length-prefixed block.
  void put_archive(const ArchiveWriter& inner) { put_string(inner.bytes()); }

  const std::string& bytes() const { return bytes_; }

 private:
  std::string bytes_;
};

class ArchiveReader {
 public:
  /// Reads `bytes` (which must outlive the reader); `source` names the file in messages.
  ArchiveReader(std::string_view bytes, std::string source)
      : bytes_(bytes), source_(std::move(source)) {}

  template <class T>
    requires std::is_trivially_copyable_v<T>
  T get(const char* field) {
    T value;
    take(&value, sizeof(T), field);
    return value;
  }
  /// Reads an array whose length must be exactly `out.size()`.
  template <class T>
    requires std::is_trivially_copyable_v<T>
  void get_array(T* out, std::size_t n, const char* field) {
    const auto stored = get<std::uint64_t>(field);
    if (stored != n) fail(field, fmt::format("has {} values where {} were expected", stored, n));
    take(out, n * sizeof(T), field);
  }
  template <class T>
    requires std::is_trivially_copyable_v<T>
  void get_array(std::span<T> out, const char* field) {
    get_array(out.data(), out.size(), field);
  }
  /// Reads an array of any length up to `max_size`.
  template <class T>
    requires std::is_trivially_copyable_v<T>
  std::vector<T> get_vector(const char* field, std::uint64_t max_size) {
    const auto n = get<std::uint64_t>(field);
    if (n > max_size || n > remaining() / sizeof(T))
      fail(field, fmt::format("claims {} values, more than the file holds", n));
    std::vector<T> out(n);
    take(out.data(), n * sizeof(T), field);
    return out;
  }
  std::string get_string(const char* field, std::uint64_t max_size = 1u << 30);
  void get_rng(Rng& rng, const char* field);
  /// The bytes of a nested archive (a view into this reader's bytes).
  std::string_view get_archive(const char* field);

  std::size_t remaining() const { return bytes_.size() - position_; }
  bool done() const { return position_ == bytes_.size(); }
  /// @throws ParseError unless every byte was read.
  void expect_done() const;
  const std::string& source() const { return source_; }
  [[noreturn]] void fail(const char* field, const std::string& problem) const;

 private:
  void take(void* out, std::size_t n, const char* field);
  std::string_view bytes_;
  std::string source_;
  std::size_t position_ = 0;
};

/// Writes `payload` framed as a dsrl archive file of kind `magic` (8 characters) and `version`.
/// @throws Error if the file cannot be written.
void write_archive_file(const std::string& path, std::string_view magic, std::uint32_t version,
                        std::string_view payload);

/// Reads a file written by write_archive_file and returns its payload.
/// @throws Error if it cannot be opened; ParseError if it is not a file of kind `magic`, is of
/// another version ("written by another dsrl version"), truncated or corrupt.
std::string read_archive_file(const std::string& path, std::string_view magic,
                              std::uint32_t version);

/// The same for a kind read in several versions: any from `oldest` to `version`, the file's in
/// `*found` (may be null).
std::string read_archive_file(const std::string& path, std::string_view magic,
                              std::uint32_t oldest, std::uint32_t version, std::uint32_t* found);

/// The same checks on bytes already in memory (a fuzzer's input); `source` names them.
std::string_view archive_payload(std::string_view file, std::string_view magic,
                                 std::uint32_t version, const std::string& source);

/// Writes `text` to `path` through a temporary file and a rename.
/// @throws Error if it cannot be written.
void write_file_atomically(const std::string& path, std::string_view text);

/// Why the file at `path` cannot be read, as one line naming it as `what` ("task file"):
/// "task file 'x' does not exist", "... is a directory", "task file 'x': permission denied" or
/// "task file 'x' cannot be read (the system's reason)"; "" if it can be opened for reading.
std::string input_file_problem(const std::string& path, std::string_view what = "file");

/// The same for a directory to read from: "run directory 'x' does not exist", "... is not a
/// directory", "run directory 'x': permission denied"; "" if it can be listed.
std::string input_directory_problem(const std::string& path, std::string_view what);

/// The whole file. @throws Error with input_file_problem's line if it cannot be read.
std::string read_text_file(const std::string& path, std::string_view what = "file");

/// FNV-1a over 8-byte words (then the tail bytes), cheap enough for a replay buffer.
std::uint64_t checksum64(std::string_view bytes);

}  // namespace dsrl
