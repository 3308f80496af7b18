#pragma once
/// \file semihosting.hpp
/// The bare-metal test programs' I/O (tests/target/): ARM semihosting calls, which QEMU answers
/// with `-semihosting-config enable=on`. No C library stdio (newlib's printf would bring its
/// heap): text goes out line by line, numbers as hexadecimal bit patterns.

#include <bit>
#include <cstdint>

namespace balcal::target {

/// One semihosting call: operation `op` with parameter block `arg`, result in r0.
inline int semihost(int op, const void* arg) noexcept {
  register int r0 asm("r0") = op;
  register const void* r1 asm("r1") = arg;
  asm volatile("bkpt 0xab" : "+r"(r0) : "r"(r1) : "memory");
  return r0;
}

/// A line buffer written with SYS_WRITE0 (one call per line, not per character).
class Line {
 public:
  Line& text(const char* s) noexcept {
    while (*s != '\0' && length_ < capacity - 2) buffer_[length_++] = *s++;
    return *this;
  }
  Line& hex(std::uint32_t v) noexcept {
    constexpr char digits[] = "0123456789abcdef";
    for (int shift = 28; shift >= 0; shift -= 4) put(digits[(v >> shift) & 0xfu]);
    return *this;
  }
  Line& integer(int v) noexcept {
    if (v < 0) {
      put('-');
      v = -v;
    }
    char digits[12];
    int n = 0;
    do {
      digits[n++] = static_cast<char>('0' + v % 10);
      v /= 10;
    } while (v != 0);
    while (n > 0) put(digits[--n]);
    return *this;
  }
  /// A float as its IEEE-754 bit pattern, 8 hex digits.
  Line& bits(float v) noexcept { return hex(std::bit_cast<std::uint32_t>(v)); }
  Line& space() noexcept { return put(' '); }
  /// Ends the line and writes it.
  void write() noexcept {
    buffer_[length_++] = '\n';
    buffer_[length_] = '\0';
    semihost(0x04, buffer_);  // SYS_WRITE0
    length_ = 0;
  }

 private:
  static constexpr int capacity = 256;
  Line& put(char c) noexcept {
    if (length_ < capacity - 2) buffer_[length_++] = c;
    return *this;
  }
  char buffer_[capacity] = {};
  int length_ = 0;
};

/// Ends the emulation: SYS_EXIT with "application exit" (QEMU exits 0) or a run-time error
/// (QEMU exits 1).
[[noreturn]] inline void exit(bool success) noexcept {
  semihost(0x18, reinterpret_cast<const void*>(success ? 0x20026 : 0x20023));
  while (true) {
  }
}

}  // namespace balcal::target
