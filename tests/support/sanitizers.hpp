#pragma once
// EFG_TEST_ASAN / EFG_TEST_TSAN: 1 when the test program is built with AddressSanitizer /
// ThreadSanitizer. GCC defines __SANITIZE_ADDRESS__ and __SANITIZE_THREAD__; Clang answers
// __has_feature instead.

#if defined(__SANITIZE_ADDRESS__)
#define EFG_TEST_ASAN 1
#elif defined(__has_feature)
#if __has_feature(address_sanitizer)
#define EFG_TEST_ASAN 1
#endif
#endif
#ifndef EFG_TEST_ASAN
#define EFG_TEST_ASAN 0
#endif

#if defined(__SANITIZE_THREAD__)
#define EFG_TEST_TSAN 1
#elif defined(__has_feature)
#if __has_feature(thread_sanitizer)
#define EFG_TEST_TSAN 1
#endif
#endif
#ifndef EFG_TEST_TSAN
#define EFG_TEST_TSAN 0
#endif
