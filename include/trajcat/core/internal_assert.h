#pragma once
/// The second tier of checks. TRAJCAT_CHECK (core/error.h) is for what a user can get wrong and
/// throws trajcat::Error; TRAJCAT_ASSERT(condition) states an invariant of trajcat's own code (an
/// index inside its array, a size the caller has already checked). It is armed in Debug builds
/// (no NDEBUG) and in sanitizer and fuzz builds (TRAJCAT_ARM_ASSERTS, defined by the CMake
/// options TRAJCAT_SANITIZE and TRAJCAT_FUZZ) and compiles to nothing in Release builds.
/// A failed assertion is a bug in trajcat, never bad input: it prints
/// "trajcat: internal error: assertion 'CONDITION' failed at FILE:LINE" and aborts, so that a
/// sanitizer, a debugger or the fuzzer stops where the invariant broke.

namespace trajcat {

[[noreturn]] void internal_assert_failed(const char* condition, const char* file, int line);

}  // namespace trajcat

#if !defined(NDEBUG) || defined(TRAJCAT_ARM_ASSERTS)
#define TRAJCAT_ASSERT(condition)     \
  ((condition) ? static_cast<void>(0) \
               : ::trajcat::internal_assert_failed(#condition, __FILE__, __LINE__))
#else
#define TRAJCAT_ASSERT(condition) static_cast<void>(0)
#endif
