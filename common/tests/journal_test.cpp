#include "retarget/common/journal.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <limits>

namespace retarget::journal {
namespace {

std::string TempPath(const std::string& name) {
  const auto dir = std::filesystem::temp_directory_path() /
                   ("retarget-journal-test-" + std::to_string(::getpid()) + "-" + name);
  std::filesystem::remove_all(dir);
  return (dir / "journal.log").string();
}

TEST(Journal, FieldsRoundTripExactly) {
  const double values[] = {0.0, -0.0, 1.0 / 3.0, 1e-300, -7.25e200, std::numeric_limits<double>::infinity(),
                           std::numeric_limits<double>::denorm_min()};
  Fields f("T");
  f.Add("a b%c\nd").Add("").Add(std::uint64_t{18446744073709551615ull});
  for (double v : values) f.Add(v);
  const Record r(f.str());
  EXPECT_EQ(r.tag(), "T");
  EXPECT_EQ(r.Text(1), "a b%c\nd");
  EXPECT_EQ(r.Text(2), "");
  EXPECT_EQ(r.Unsigned(3), 18446744073709551615ull);
  for (std::size_t i = 0; i < std::size(values); ++i) {
    EXPECT_EQ(r.Number(4 + i), values[i]) << i;
    EXPECT_EQ(std::signbit(r.Number(4 + i)), std::signbit(values[i])) << i;
  }
  EXPECT_TRUE(std::isnan(Record(Fields("N").Add(std::nan("")).str()).Number(1)));
}

TEST(Journal, MalformedFieldsThrow) {
  const Record r("T abc %4 12x");
  EXPECT_THROW(r.Unsigned(1), std::runtime_error);
  EXPECT_THROW(r.Text(2), std::runtime_error);
  EXPECT_THROW(r.Number(3), std::runtime_error);
  EXPECT_THROW(r.Text(9), std::runtime_error);
  EXPECT_THROW(Record(""), std::runtime_error);
}

TEST(Journal, FileKeepsSyncedRecordsAcrossReopen) {
  const std::string path = TempPath("reopen");
  {
    FileJournal j(path);
    j.Append("A 1");
    j.Append("A 2");
    j.Sync();
    j.Append("A 3");  // never synced: lost with the process
  }
  FileJournal again(path);
  EXPECT_EQ(again.Load(), (std::vector<std::string>{"A 1", "A 2"}));
  again.Append("B 1");
  again.Sync();
  EXPECT_EQ(again.Load(), (std::vector<std::string>{"A 1", "A 2", "B 1"}));
}

TEST(Journal, TornLastLineIsDropped) {
  const std::string path = TempPath("torn");
  {
    FileJournal j(path);
    j.Append("A 1");
    j.Sync();
  }
  std::ofstream(path, std::ios::app) << "A 2 par";  // a crash in the middle of a write
  FileJournal j(path);
  EXPECT_EQ(j.Load(), (std::vector<std::string>{"A 1"}));
}

TEST(Journal, RewriteReplacesEverything) {
  const std::string path = TempPath("rewrite");
  FileJournal j(path);
  for (int i = 0; i < 10; ++i) j.Append("A " + std::to_string(i));
  j.Sync();
  j.Rewrite({"S 9"});
  j.Append("A 10");
  j.Sync();
  EXPECT_EQ(j.Load(), (std::vector<std::string>{"S 9", "A 10"}));
  EXPECT_FALSE(std::filesystem::exists(path + ".new"));
  const auto perms = std::filesystem::status(path).permissions();
  EXPECT_EQ(perms & std::filesystem::perms::others_all, std::filesystem::perms::none);
}

TEST(Journal, UnwritableFolderIsAClearError) {
  try {
    FileJournal j("/proc/retarget-no-such/journal.log");
    FAIL() << "opened a journal in /proc";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("/proc/retarget-no-such"), std::string::npos) << e.what();
  }
}

TEST(Journal, MemoryCrashLosesUnsynced) {
  MemoryJournal j;
  j.Append("A 1");
  j.Sync();
  j.Append("A 2");
  j.Crash();
  EXPECT_EQ(j.Load(), (std::vector<std::string>{"A 1"}));
}

TEST(Journal, DefaultStateDirHonoursTheEnvironment) {
  ::setenv("RETARGET_STATE_DIR", "/srv/state", 1);
  EXPECT_EQ(DefaultStateDir(7, "planner"), "/srv/state/domain-7/planner");
  ::unsetenv("RETARGET_STATE_DIR");
  ::setenv("XDG_STATE_HOME", "/x", 1);
  EXPECT_EQ(DefaultStateDir(0, "executor"), "/x/retarget/domain-0/executor");
  ::unsetenv("XDG_STATE_HOME");
}

}  // namespace
}  // namespace retarget::journal
