// util/files.hpp and util/text.hpp: files are created, never written
// through a link found in their place; whole-file reads are bounded before
// they start; the string checks name the field and hold each bound exactly.
#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <sys/stat.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <functional>
#include <sstream>
#include <string>

#include "util/files.hpp"
#include "util/text.hpp"

namespace og {
namespace {

namespace fs = std::filesystem;
using ::testing::HasSubstr;

fs::path fresh_dir(const std::string& name) {
  const fs::path d = fs::path(::testing::TempDir()) / ("og_files_" + name);
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

std::string slurp(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

void put(const fs::path& p, const std::string& text) { std::ofstream(p, std::ios::binary) << text; }

// Content and modification time of a file, to show it was not touched.
struct Snapshot {
  std::string bytes;
  timespec mtime{};
  explicit Snapshot(const fs::path& p) : bytes(slurp(p)) {
    struct stat st {};
    EXPECT_EQ(::stat(p.c_str(), &st), 0);
    mtime = st.st_mtim;
  }
  bool operator==(const Snapshot& o) const {
    return bytes == o.bytes && mtime.tv_sec == o.mtime.tv_sec && mtime.tv_nsec == o.mtime.tv_nsec;
  }
};

std::string error_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const FileError& e) {
    return e.what();
  }
  return "";
}

TEST(NewFile, RefusesASymlinkNamingItAndLeavesItsTargetAlone) {
  const fs::path d = fresh_dir("symlink");
  put(d / "victim", std::string(51716, 'v'));
  const Snapshot before(d / "victim");
  fs::create_symlink(d / "victim", d / "trajectory.csv");
  const std::string err = error_of([&] { NewFile::create((d / "trajectory.csv").string()); });
  EXPECT_THAT(err, HasSubstr((d / "trajectory.csv").string()));
  EXPECT_THAT(err, HasSubstr("symbolic link"));
  EXPECT_TRUE(Snapshot(d / "victim") == before);
  EXPECT_TRUE(fs::is_symlink(d / "trajectory.csv"));
  // a dangling link too: creating through it would make its target
  fs::create_symlink(d / "made", d / "dangling");
  EXPECT_THAT(error_of([&] { NewFile::create((d / "dangling").string()); }),
              HasSubstr("symbolic link"));
  EXPECT_FALSE(fs::exists(d / "made"));
}

// A hard link is a regular file: the name is replaced, the other name's
// file (another inode now) keeps its bytes.
TEST(NewFile, ReplacesAnEarlierFileWithoutWritingIntoIt) {
  const fs::path d = fresh_dir("hardlink");
  put(d / "victim", "precious\n");
  const Snapshot before(d / "victim");
  fs::create_hard_link(d / "victim", d / "summary.json");
  {
    NewFile f = NewFile::create((d / "summary.json").string());
    ASSERT_TRUE(f.write_all("new\n"));
    ASSERT_TRUE(f.close());
  }
  EXPECT_EQ(slurp(d / "summary.json"), "new\n");
  EXPECT_TRUE(Snapshot(d / "victim") == before);
  EXPECT_EQ(fs::hard_link_count(d / "victim"), 1u);
}

TEST(NewFile, RefusesANameThatIsNotARegularFile) {
  const fs::path d = fresh_dir("dir");
  fs::create_directories(d / "episode.png");
  EXPECT_THAT(error_of([&] { NewFile::create((d / "episode.png").string()); }),
              HasSubstr("not a regular file"));
  EXPECT_THAT(error_of([&] { NewFile::create((d / "no" / "such" / "dir").string()); }),
              HasSubstr("cannot create"));
}

TEST(NewFile, TruncatesOnlyItsOwnFile) {
  const fs::path d = fresh_dir("truncate");
  NewFile f = NewFile::create((d / "t.csv").string());
  ASSERT_TRUE(f.write_all("header\nrow 1\npart of row 2"));
  ASSERT_TRUE(f.truncate(13));
  f.close();
  EXPECT_EQ(slurp(d / "t.csv"), "header\nrow 1\n");
}

TEST(WriteFileReplacing, ReplacesAtomicallyAndRefusesLinksAtEitherName) {
  const fs::path d = fresh_dir("replacing");
  write_file_replacing((d / "summary.json").string(), "one\n");
  write_file_replacing((d / "summary.json").string(), "two\n");
  EXPECT_EQ(slurp(d / "summary.json"), "two\n");
  EXPECT_FALSE(fs::exists(d / "summary.json.tmp"));

  put(d / "victim", "keep me\n");
  const Snapshot before(d / "victim");
  fs::create_symlink(d / "victim", d / "linked.json");
  EXPECT_THAT(error_of([&] { write_file_replacing((d / "linked.json").string(), "x"); }),
              HasSubstr((d / "linked.json").string() + "' is a symbolic link"));
  fs::create_symlink(d / "victim", d / "sweep.csv.tmp");
  EXPECT_THAT(error_of([&] { write_file_replacing((d / "sweep.csv").string(), "x"); }),
              HasSubstr((d / "sweep.csv.tmp").string() + "' is a symbolic link"));
  EXPECT_FALSE(fs::exists(d / "sweep.csv"));
  EXPECT_TRUE(Snapshot(d / "victim") == before);
}

// A file one byte past the bound is refused by its size, before a byte is
// read: a sparse file of 64 GiB is refused as fast as one of bound + 1.
TEST(ReadFileBounded, RefusesByItsSizeBeforeReading) {
  const fs::path d = fresh_dir("bounded");
  const std::uintmax_t bound = 1000;
  put(d / "at.txt", std::string(bound, 'a'));
  EXPECT_EQ(read_file_bounded((d / "at.txt").string(), bound, "test").size(), bound);
  put(d / "over.txt", std::string(bound + 1, 'a'));
  const std::string err =
      error_of([&] { read_file_bounded((d / "over.txt").string(), bound, "test"); });
  EXPECT_THAT(err, HasSubstr((d / "over.txt").string()));
  EXPECT_THAT(err, HasSubstr("1001 bytes, more than the 1000 bytes a test file may hold"));
  { std::ofstream(d / "huge.txt"); }
  fs::resize_file(d / "huge.txt", std::uintmax_t{64} << 30);  // sparse: no disk used
  EXPECT_THAT(error_of([&] { read_file_bounded((d / "huge.txt").string(), bound, "test"); }),
              HasSubstr("68719476736 bytes (65536.0 MiB), more than the 1000 bytes"));
}

// A device or pipe has no size to go by: it is read to the bound and one
// byte more, then refused.
TEST(ReadFileBounded, StopsAStreamPastTheBound) {
  EXPECT_THAT(error_of([] { read_file_bounded("/dev/zero", 1 << 20, "scenario"); }),
              HasSubstr("'/dev/zero' holds more than the 1048576 bytes (1.0 MiB) a scenario "
                        "file may hold"));
  EXPECT_THAT(error_of([] { read_file_bounded("/nonexistent-og/x", 10, "scenario"); }),
              HasSubstr("cannot open file"));
}

TEST(CheckFileSize, NamesTheFileItsSizeAndTheBound) {
  const fs::path d = fresh_dir("check");
  put(d / "profiles.xml", std::string(2049, ' '));
  EXPECT_NO_THROW(check_file_size((d / "profiles.xml").string(), 2049, "DDS"));
  EXPECT_THAT(error_of([&] { check_file_size((d / "profiles.xml").string(), 2048, "DDS"); }),
              HasSubstr("profiles.xml' is 2049 bytes, more than the 2048 bytes"));
}

TEST(TextChecks, IdentifiersHoldTheirBoundExactly) {
  EXPECT_EQ(id_problem("world_id", std::string(64, 'w'), 64), "");
  EXPECT_THAT(id_problem("world_id", std::string(65, 'w'), 64),
              HasSubstr("world_id has 65 characters, more than 64"));
  EXPECT_THAT(id_problem("agent_id", "", 64), HasSubstr("agent_id is empty"));
  EXPECT_THAT(id_problem("agent_id", "car 1", 64), HasSubstr("printable ASCII"));
  EXPECT_THAT(id_problem("agent_id", "car1\nrejected: forged", 64),
              HasSubstr("'car1\\x0arejected: forged'"));
  EXPECT_THAT(id_problem("agent_id", "caf\xc3\xa9", 64), HasSubstr("'caf\\xc3\\xa9'"));
}

TEST(TextChecks, FreeTextHoldsItsBoundAndNoControlCharacter) {
  EXPECT_EQ(text_problem("status_reason", std::string(128, 'r'), 128), "");
  EXPECT_EQ(text_problem("status_reason", "", 128), "");
  EXPECT_EQ(text_problem("status_reason", "caf\xc3\xa9 ok", 128), "");
  EXPECT_THAT(text_problem("status_reason", std::string(129, 'r'), 128),
              HasSubstr("status_reason has 129 characters, more than 128"));
  EXPECT_THAT(text_problem("error", "a\x1b[2Jb", 128), HasSubstr("control character"));
  EXPECT_THAT(text_problem("error", "tab\there", 128), HasSubstr("control character"));
}

TEST(TextChecks, PrintableMakesTextTheCheckAccepts) {
  const std::string long_reason = "cannot write\n" + std::string(300, 'x');
  const std::string p = printable(long_reason, 128);
  EXPECT_EQ(p.size(), 128u);
  EXPECT_EQ(p.substr(0, 13), "cannot write ");
  EXPECT_EQ(p.substr(125), "...");
  EXPECT_EQ(text_problem("status_reason", p, 128), "");
  EXPECT_EQ(printable("short", 128), "short");
}

TEST(TextChecks, ShownEscapesAndCuts) {
  EXPECT_EQ(shown("a'b\\c"), "'a\\x27b\\x5cc'");
  EXPECT_EQ(shown(std::string(100, 'x'), 4), "'xxxx...'");
}

}  // namespace
}  // namespace og
