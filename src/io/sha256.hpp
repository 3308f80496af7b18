#pragma once
/// \file sha256.hpp
/// SHA-256 (FIPS 180-4) of bytes and of files: the provenance of a calibration file's sources.

#include <array>
#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>

namespace balcal::app {

/// Incremental SHA-256: update() any number of times, then hex_digest() once.
class Sha256 {
 public:
  Sha256() noexcept;
  void update(const void* data, std::size_t size) noexcept;
  void update(std::string_view bytes) noexcept { update(bytes.data(), bytes.size()); }
  /// The 32-byte digest; finishes the hash (no update() after it).
  [[nodiscard]] std::array<std::uint8_t, 32> digest() noexcept;
  /// digest() as 64 lowercase hexadecimal digits.
  [[nodiscard]] std::string hex_digest();

 private:
  void compress(const std::uint8_t* block) noexcept;

  std::array<std::uint32_t, 8> state_;
  std::array<std::uint8_t, 64> buffer_{};
  std::size_t buffered_ = 0;
  std::uint64_t total_bytes_ = 0;
};

/// SHA-256 of `bytes`, lowercase hex.
[[nodiscard]] std::string sha256_hex(std::string_view bytes);

/// SHA-256 of the file at `path`, lowercase hex. Throws std::runtime_error when it cannot be read.
[[nodiscard]] std::string sha256_file_hex(const std::string& path);

}  // namespace balcal::app
