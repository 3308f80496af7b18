/// \file negative_promotion.cpp
/// Must NOT compile with -Wdouble-promotion -Werror (tests/target/CMakeLists.txt, the
/// firmware_double_promotion check): a float promoted to double implicitly, as a stray `1.0`
/// literal does.

float scaled(float x) { return static_cast<float>(x * 1.0); }
