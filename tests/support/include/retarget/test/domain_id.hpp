#pragma once

/// @file
/// DDS domain ids for tests that run in parallel (ctest -j) on one machine.

#include <string_view>

namespace retarget::test {

/// A DDS domain id in 1..232 that no other process on this machine currently holds through
/// this function, so concurrently running tests never hear each other.
///
/// - If the environment variable RETARGET_TEST_DOMAIN_ID is set, it is returned as is
///   (0..232; anything else throws std::runtime_error) to debug one test on a chosen domain.
/// - Otherwise the search starts at an id derived from `test_name` and this process's pid and
///   claims the first free one by an exclusive flock() on
///   $TMPDIR/retarget-test-domains/<id>.lock (default /tmp). The lock is held until this
///   process exits (the kernel drops it even on a crash); children do not inherit it.
///   Domain 0, the default of interactive runs, is never returned.
/// The same `test_name` gives the same id again within one process.
/// @throws std::runtime_error if every id is taken or the lock folder cannot be created.
int UniqueDomainId(std::string_view test_name);

}  // namespace retarget::test
