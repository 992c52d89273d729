/// @file serialize.hpp
/// @brief A versioned, checksummed binary archive of named arrays, written atomically, and
/// the save/load functions of networks and optimiser states built on it.
///
/// File layout (little-endian):
/// | offset | bytes | field |
/// |---|---|---|
/// | 0 | 8 | magic `DPOMDPAR` |
/// | 8 | 4 | format version (archive_format_version) |
/// | 12 | 4 | number of sections |
/// | 16 | 8 | payload length in bytes |
/// | 24 | 4 | CRC-32 (zlib polynomial) of the payload |
/// | 28 | 4 | CRC-32 of bytes 0 to 27 |
/// | 32 | ... | payload: per section, in name order: name length (u32), name, type (u8), data length (u64), data |
///
/// Reading checks every one of these and names the file and what is wrong: not an archive,
/// a newer format, truncated, corrupt (checksum), a missing section or one of the wrong
/// type or size. Writing is atomic (io::write_file_atomically): a crash leaves either the
/// old file or the new one, never a partial file.
#pragma once

#include <array>
#include <bit>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <span>
#include <stdexcept>
#include <string>
#include <string_view>
#include <type_traits>
#include <vector>

#include "decpomdp/atomic_file.hpp"
#include "decpomdp/nn/adam.hpp"
#include "decpomdp/nn/mlp.hpp"

namespace decpomdp::nn {

static_assert(std::endian::native == std::endian::little, "archives are little-endian; big-endian hosts are unsupported");

/// @brief The archive format this library writes (and the newest it reads).
inline constexpr std::uint32_t archive_format_version = 1;

/// @brief CRC-32 as zlib computes it (reflected polynomial 0xEDB88320).
/// @param data The bytes.
/// @param crc A previous result to continue from (0 to start).
/// @return The checksum.
[[nodiscard]] inline std::uint32_t crc32(std::span<const std::byte> data, std::uint32_t crc = 0) noexcept {
  static constexpr std::array<std::uint32_t, 256> table = [] {
    std::array<std::uint32_t, 256> t{};
    for (std::uint32_t i = 0; i < 256; ++i) {
      std::uint32_t c = i;
      for (int k = 0; k < 8; ++k) c = (c & 1U) != 0 ? 0xEDB88320U ^ (c >> 1U) : c >> 1U;
      t[i] = c;
    }
    return t;
  }();
  crc = ~crc;
  for (std::byte b : data) crc = table[(crc ^ static_cast<std::uint32_t>(b)) & 0xFFU] ^ (crc >> 8U);
  return ~crc;
}

/// @brief Named arrays and texts, serialised with a format version and checksums.
///
/// @code
/// decpomdp::nn::Archive out;
/// out.put<float>("actor/parameters", params);
/// out.put_text("meta", R"({"algorithm": "mappo"})");
/// out.write("run/policy.ckpt");                       // atomic
/// auto in = decpomdp::nn::Archive::read("run/policy.ckpt");
/// std::vector<float> p = in.get<float>("actor/parameters");
/// @endcode
class Archive {
 public:
  /// @brief The element type of a section.
  enum class Type : std::uint8_t { f32 = 1, f64 = 2, u64 = 3, i32 = 4, u8 = 5, text = 6 };

  /// @brief The type tag of an element type.
  /// @tparam T float, double, std::uint64_t, std::int32_t or std::uint8_t.
  /// @return Its tag.
  template <class T>
  [[nodiscard]] static constexpr Type type_of() {
    if constexpr (std::is_same_v<T, float>) return Type::f32;
    else if constexpr (std::is_same_v<T, double>) return Type::f64;
    else if constexpr (std::is_same_v<T, std::uint64_t>) return Type::u64;
    else if constexpr (std::is_same_v<T, std::int32_t>) return Type::i32;
    else if constexpr (std::is_same_v<T, std::uint8_t>) return Type::u8;
    else static_assert(sizeof(T) == 0, "Archive: unsupported element type");
  }

  /// @brief The name of a type tag.
  /// @param t The tag.
  /// @return "f32", "f64", "u64", "i32", "u8" or "text".
  [[nodiscard]] static constexpr std::string_view type_name(Type t) noexcept {
    switch (t) {
      case Type::f32: return "f32";
      case Type::f64: return "f64";
      case Type::u64: return "u64";
      case Type::i32: return "i32";
      case Type::u8: return "u8";
      case Type::text: return "text";
    }
    return "unknown";
  }

  Archive() = default;
  /// @brief An empty archive whose error messages name @p source.
  /// @param source A file name or description.
  explicit Archive(std::string source) : source_(std::move(source)) {}

  /// @brief Stores an array (replacing a section of the same name).
  /// @tparam T The element type.
  /// @param name The section's name.
  /// @param values The elements.
  template <class T>
  void put(std::string_view name, std::span<const T> values) {
    Section& s = sections_[std::string(name)];
    s.type = type_of<T>();
    s.data.resize(values.size_bytes());
    if (!values.empty()) std::memcpy(s.data.data(), values.data(), values.size_bytes());
  }
  /// @brief Stores an Eigen vector.
  /// @tparam T The element type.
  /// @param name The section's name.
  /// @param values The vector.
  template <class T>
  void put(std::string_view name, const Vector<T>& values) {
    put<T>(name, std::span<const T>(values.data(), static_cast<std::size_t>(values.size())));
  }
  /// @brief Stores a std::vector.
  /// @tparam T The element type.
  /// @param name The section's name.
  /// @param values The elements.
  template <class T>
  void put(std::string_view name, const std::vector<T>& values) {
    put<T>(name, std::span<const T>(values));
  }
  /// @brief Stores a text (JSON metadata, names).
  /// @param name The section's name.
  /// @param text The text.
  void put_text(std::string_view name, std::string_view text) {
    Section& s = sections_[std::string(name)];
    s.type = Type::text;
    s.data.resize(text.size());
    if (!text.empty()) std::memcpy(s.data.data(), text.data(), text.size());
  }

  /// @brief Whether a section exists.
  /// @param name The section's name.
  /// @return true if present.
  [[nodiscard]] bool contains(std::string_view name) const { return sections_.find(name) != sections_.end(); }

  /// @brief The bytes the sections' contents hold (the file adds its names and headers).
  /// @return The sum of the sections' sizes.
  [[nodiscard]] std::size_t content_size() const noexcept {
    std::size_t total = 0;
    for (const auto& [name, s] : sections_) total += s.data.size();
    return total;
  }

  /// @brief The names of all sections, in order.
  /// @return The names.
  [[nodiscard]] std::vector<std::string> names() const {
    std::vector<std::string> out;
    for (const auto& [name, s] : sections_) out.push_back(name);
    return out;
  }

  /// @brief Reads an array.
  /// @tparam T The element type it must have.
  /// @param name The section's name.
  /// @return Its elements.
  /// @throws std::runtime_error if it is missing or of another type.
  template <class T>
  [[nodiscard]] std::vector<T> get(std::string_view name) const {
    const Section& s = section(name, type_of<T>());
    std::vector<T> out(s.data.size() / sizeof(T));
    if (!out.empty()) std::memcpy(out.data(), s.data.data(), s.data.size());
    return out;
  }

  /// @brief Reads an array of a known length into caller memory.
  /// @tparam T The element type it must have.
  /// @param name The section's name.
  /// @param out Receives exactly `out.size()` elements.
  /// @throws std::runtime_error if it is missing, of another type or of another length.
  template <class T>
  void get_into(std::string_view name, std::span<T> out) const {
    const Section& s = section(name, type_of<T>());
    if (s.data.size() != out.size_bytes()) {
      fail("section '" + std::string(name) + "' holds " + std::to_string(s.data.size() / sizeof(T)) +
           " values, expected " + std::to_string(out.size()));
    }
    if (!out.empty()) std::memcpy(out.data(), s.data.data(), s.data.size());
  }
  /// @brief Reads an array of a known length into an Eigen vector.
  /// @tparam T The element type it must have.
  /// @param name The section's name.
  /// @param out Receives exactly `out.size()` elements.
  template <class T>
  void get_into(std::string_view name, Vector<T>& out) const {
    get_into<T>(name, std::span<T>(out.data(), static_cast<std::size_t>(out.size())));
  }

  /// @brief Reads a text.
  /// @param name The section's name.
  /// @return The text.
  /// @throws std::runtime_error if it is missing or not a text.
  [[nodiscard]] std::string text(std::string_view name) const {
    const Section& s = section(name, Type::text);
    return std::string(reinterpret_cast<const char*>(s.data.data()), s.data.size());
  }

  /// @brief What error messages call this archive.
  /// @return The file name or description.
  [[nodiscard]] const std::string& source() const noexcept { return source_; }

  /// @brief Throws a std::runtime_error that names the archive.
  /// @param what What is wrong.
  [[noreturn]] void fail(const std::string& what) const {
    throw std::runtime_error((source_.empty() ? std::string("archive") : source_) + ": " + what);
  }

  /// @brief The serialised archive (header and payload).
  /// @return The bytes of the file.
  [[nodiscard]] std::vector<std::byte> bytes() const {
    std::vector<std::byte> out(header_size);
    for (const auto& [name, s] : sections_) {
      append_value(out, static_cast<std::uint32_t>(name.size()));
      append_bytes(out, name.data(), name.size());
      append_value(out, static_cast<std::uint8_t>(s.type));
      append_value(out, static_cast<std::uint64_t>(s.data.size()));
      append_bytes(out, s.data.data(), s.data.size());
    }
    const std::span<const std::byte> payload(out.data() + header_size, out.size() - header_size);
    std::memcpy(out.data(), magic.data(), magic.size());
    write_at(out, 8, archive_format_version);
    write_at(out, 12, static_cast<std::uint32_t>(sections_.size()));
    write_at(out, 16, static_cast<std::uint64_t>(payload.size()));
    write_at(out, 24, crc32(payload));
    write_at(out, 28, crc32(std::span<const std::byte>(out.data(), 28)));
    return out;
  }

  /// @brief Parses and verifies serialised bytes.
  /// @param data The bytes of a file.
  /// @param source What error messages call it.
  /// @return The archive.
  /// @throws std::runtime_error naming @p source and the problem.
  [[nodiscard]] static Archive parse(std::span<const std::byte> data, std::string source) {
    Archive a(std::move(source));
    if (data.size() < magic.size() || std::memcmp(data.data(), magic.data(), magic.size()) != 0) {
      a.fail(data.size() < magic.size() ? "truncated: the file is shorter than the archive header"
                                        : "not a decpomdp archive (bad magic bytes)");
    }
    if (data.size() < header_size) a.fail("truncated: the file is shorter than the archive header");
    const auto version = read_at<std::uint32_t>(data, 8);
    if (read_at<std::uint32_t>(data, 28) != crc32(data.first(28))) a.fail("corrupt header (checksum mismatch)");
    if (version > archive_format_version) {
      a.fail("format version " + std::to_string(version) + " is newer than this library's " +
             std::to_string(archive_format_version));
    }
    if (version == 0) a.fail("format version 0 is not a valid version");
    const auto count = read_at<std::uint32_t>(data, 12);
    const auto length = read_at<std::uint64_t>(data, 16);
    if (data.size() - header_size < length) {
      a.fail("truncated: the header announces " + std::to_string(length) + " payload bytes, the file holds " +
             std::to_string(data.size() - header_size));
    }
    if (data.size() - header_size > length) a.fail("corrupt: trailing bytes after the payload");
    const auto payload = data.subspan(header_size);
    if (read_at<std::uint32_t>(data, 24) != crc32(payload)) a.fail("corrupt payload (checksum mismatch)");
    std::size_t at = 0;
    auto need = [&](std::size_t bytes) {
      if (payload.size() - at < bytes) a.fail("corrupt: a section runs past the end of the payload");
    };
    for (std::uint32_t i = 0; i < count; ++i) {
      need(4);
      const auto name_length = read_at<std::uint32_t>(payload, at);
      at += 4;
      need(name_length);
      std::string name(reinterpret_cast<const char*>(payload.data() + at), name_length);
      at += name_length;
      need(9);
      const auto type = static_cast<Type>(read_at<std::uint8_t>(payload, at));
      const auto bytes = read_at<std::uint64_t>(payload, at + 1);
      at += 9;
      need(bytes);
      if (type_name(type) == "unknown") a.fail("corrupt: section '" + name + "' has an unknown type");
      Section& s = a.sections_[name];
      s.type = type;
      s.data.assign(payload.begin() + static_cast<std::ptrdiff_t>(at),
                    payload.begin() + static_cast<std::ptrdiff_t>(at + bytes));
      at += bytes;
    }
    if (at != payload.size()) a.fail("corrupt: payload longer than its sections");
    return a;
  }

  /// @brief Writes the archive atomically (see io::write_file_atomically()).
  /// @param path The target file; its folder must exist.
  /// @throws std::runtime_error with the system's reason if any step fails (the target is
  /// then unchanged).
  void write(const std::filesystem::path& path) const { io::write_file_atomically(path, bytes()); }

  /// @brief Reads and verifies an archive file.
  /// @param path The file.
  /// @return The archive.
  /// @throws std::runtime_error naming the file and the problem.
  [[nodiscard]] static Archive read(const std::filesystem::path& path) {
    std::ifstream in(path, std::ios::binary);
    if (!in) throw std::runtime_error(path.string() + ": cannot open for reading");
    std::vector<char> raw((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    if (in.bad()) throw std::runtime_error(path.string() + ": read error");
    return parse(std::as_bytes(std::span<const char>(raw)), path.string());
  }

 private:
  struct Section {
    Type type = Type::u8;
    std::vector<std::byte> data;
  };
  static constexpr std::array<char, 8> magic{'D', 'P', 'O', 'M', 'D', 'P', 'A', 'R'};
  static constexpr std::size_t header_size = 32;

  const Section& section(std::string_view name, Type type) const {
    const auto it = sections_.find(name);
    if (it == sections_.end()) fail("missing section '" + std::string(name) + "'");
    if (it->second.type != type) {
      fail("section '" + std::string(name) + "' holds " + std::string(type_name(it->second.type)) + ", expected " +
           std::string(type_name(type)));
    }
    if (type != Type::text) {
      const std::size_t width = type == Type::f32 || type == Type::i32 ? 4 : type == Type::u8 ? 1 : 8;
      if (it->second.data.size() % width != 0) fail("corrupt: section '" + std::string(name) + "' has a partial value");
    }
    return it->second;
  }
  template <class T>
  static void append_value(std::vector<std::byte>& out, T value) {
    append_bytes(out, &value, sizeof(T));
  }
  static void append_bytes(std::vector<std::byte>& out, const void* data, std::size_t n) {
    const auto* p = static_cast<const std::byte*>(data);
    out.insert(out.end(), p, p + n);
  }
  template <class T>
  static void write_at(std::vector<std::byte>& out, std::size_t at, T value) {
    std::memcpy(out.data() + at, &value, sizeof(T));
  }
  template <class T>
  static T read_at(std::span<const std::byte> data, std::size_t at) {
    T value{};
    std::memcpy(&value, data.data() + at, sizeof(T));
    return value;
  }

  std::string source_;
  std::map<std::string, Section, std::less<>> sections_;
};

/// @brief Stores a network: `<prefix>/spec` (JSON) and `<prefix>/parameters`.
/// @param archive The archive.
/// @param prefix The section prefix (e.g. "actor/0").
/// @param net The network.
inline void save(Archive& archive, std::string_view prefix, const Mlp<float>& net) {
  const std::string p(prefix);
  archive.put_text(p + "/spec", spec_to_json(net.spec).dump());
  archive.put(p + "/parameters", net.parameters);
}

/// @brief Reads a network stored by save().
/// @param archive The archive.
/// @param prefix The section prefix.
/// @return The network.
/// @throws std::runtime_error naming the archive if sections are missing or inconsistent.
[[nodiscard]] inline Mlp<float> load_mlp(const Archive& archive, std::string_view prefix) {
  const std::string p(prefix);
  MlpSpec spec;
  try {
    spec = spec_from_json(nlohmann::json::parse(archive.text(p + "/spec")));
  } catch (const std::invalid_argument& e) {
    archive.fail("section '" + p + "/spec': " + e.what());
  } catch (const nlohmann::json::exception& e) {
    archive.fail("section '" + p + "/spec': " + e.what());
  }
  Mlp<float> net(spec);
  archive.get_into(p + "/parameters", net.parameters);
  return net;
}

/// @brief Reads parameters into an existing network, which must have the stored shape.
/// @param archive The archive.
/// @param prefix The section prefix.
/// @param net The network (its parameters are replaced).
/// @throws std::runtime_error if the stored shape differs.
inline void load_into(const Archive& archive, std::string_view prefix, Mlp<float>& net) {
  Mlp<float> stored = load_mlp(archive, prefix);
  if (!(stored.spec == net.spec)) {
    archive.fail("network '" + std::string(prefix) + "' is " + spec_to_json(stored.spec).dump() + ", expected " +
                 spec_to_json(net.spec).dump());
  }
  net.parameters = std::move(stored.parameters);
}

/// @brief Stores an Adam state: `<prefix>/first_moment`, `/second_moment`, `/steps`.
/// @param archive The archive.
/// @param prefix The section prefix.
/// @param state The state.
inline void save(Archive& archive, std::string_view prefix, const AdamState<float>& state) {
  const std::string p(prefix);
  archive.put(p + "/first_moment", state.first_moment);
  archive.put(p + "/second_moment", state.second_moment);
  archive.put<std::uint64_t>(p + "/steps", std::vector<std::uint64_t>{state.steps});
}

/// @brief Reads an Adam state stored by save() into one of the same length.
/// @param archive The archive.
/// @param prefix The section prefix.
/// @param state The state (its moments must already have the right length).
inline void load_into(const Archive& archive, std::string_view prefix, AdamState<float>& state) {
  const std::string p(prefix);
  archive.get_into(p + "/first_moment", state.first_moment);
  archive.get_into(p + "/second_moment", state.second_moment);
  std::uint64_t steps = 0;
  archive.get_into<std::uint64_t>(p + "/steps", std::span<std::uint64_t>(&steps, 1));
  state.steps = steps;
}

}  // namespace decpomdp::nn
