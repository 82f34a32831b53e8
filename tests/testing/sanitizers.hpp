#pragma once
// Tests whose numerical work takes minutes under ASan+UBSan skip there with
// the reason: CI runs both suites in under 30 minutes, the Release suite runs
// them in full, and a lighter test of the same code runs under ASan too.

#include <gtest/gtest.h>

#if defined(__SANITIZE_ADDRESS__)
#define MRNAV_SKIP_UNDER_ASAN(reason) GTEST_SKIP() << "slow under ASan (the Release suite runs it): " << (reason)
#else
#define MRNAV_SKIP_UNDER_ASAN(reason) static_cast<void>(0)
#endif
