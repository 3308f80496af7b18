/// \file negative_control.cpp
/// Images that must FAIL the image checks (tests/target/check_image.cmake): they prove that each
/// check finds what it looks for. BALCAL_NEGATIVE_CONTROL selects what creeps in:
///   double     one double multiplication, written with explicit casts (no -Wdouble-promotion
///              warning): the soft-float __aeabi_dmul
///   heap       one malloc (the linker script provides no heap and no _sbrk: a heap use in a
///              real image fails to link; here a stub _sbrk lets it link, so that the image
///              check has something to find)
///   exceptions a throw and a catch, compiled with -fexceptions: __cxa_throw, the personality
///              routine, unwind tables
/// (and negative_promotion.cpp, which must not even compile with -Wdouble-promotion -Werror).

#include <cstdlib>

#if BALCAL_NEGATIVE_CONTROL_HEAP || BALCAL_NEGATIVE_CONTROL_EXCEPTIONS
extern "C" void* _sbrk(int) { return reinterpret_cast<void*>(-1); }  // every allocation fails
#endif
#if BALCAL_NEGATIVE_CONTROL_EXCEPTIONS
void* __dso_handle = nullptr;  // crtbegin's, which -nostartfiles leaves out

[[gnu::noinline]] void check(float x) {
  if (x > 1.0f) throw x;
}
#endif

volatile float input = 1.5f;
volatile float output;

extern "C" int firmware_main() {
#if BALCAL_NEGATIVE_CONTROL_DOUBLE
  output = static_cast<float>(static_cast<double>(input) * 1.1);
#elif BALCAL_NEGATIVE_CONTROL_HEAP
  void* p = std::malloc(sizeof(float) * static_cast<unsigned>(input));
  output = p == nullptr ? 0.0f : 1.0f;
  std::free(p);
#elif BALCAL_NEGATIVE_CONTROL_EXCEPTIONS
  try {
    check(input);
    output = 0.0f;
  } catch (float x) {
    output = x;
  }
#else
#error "set BALCAL_NEGATIVE_CONTROL_DOUBLE, _HEAP or _EXCEPTIONS"
#endif
  return 0;
}
