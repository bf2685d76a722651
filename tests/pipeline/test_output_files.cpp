// The pieces that keep a run's outputs whole: atomic writes whose every
// failure names the file, frames.csv appended a row at a time, the output
// folder's lock, and the stop signals (a second one ends the process).
#include <gtest/gtest.h>
#include <sys/stat.h>
#include <unistd.h>

#include <csignal>

#include <boost/filesystem.hpp>

#include "aie/pipeline/stop_signals.hpp"
#include "output_files.hpp"
#include "run_support.hpp"

namespace fs = boost::filesystem;
using namespace aie::pipeline;
using aie::test::slurp;

namespace {

struct TempDir : aie::test::WorkDir {
  TempDir() : WorkDir("aie-output-files") {}
};

// The message of the OutputError that `write` throws; empty when none.
template <typename Write>
std::string output_error(Write write) {
  try {
    write();
  } catch (const OutputError& e) {
    return e.what();
  }
  return "";
}

bool have_dev_full() {
  struct stat st {};
  return ::stat("/dev/full", &st) == 0 && S_ISCHR(st.st_mode);
}

}  // namespace

TEST(OutputFiles, AnAtomicWriteReplacesTheFileAndLeavesNothingElse) {
  TempDir dir;
  write_file_atomically(dir.file("metrics.json"), "{\"a\": 1}\n");
  write_file_atomically(dir.file("metrics.json"), "{\"a\": 2}\n");
  EXPECT_EQ(slurp(dir.file("metrics.json")), "{\"a\": 2}\n");
  int files = 0;
  for (fs::directory_iterator it(dir.path), end; it != end; ++it) ++files;
  EXPECT_EQ(files, 1);  // no temporary left beside it
  // A link to a regular file stays a link; its target gets the content.
  write_file_atomically(dir.file("target.txt"), "old");
  fs::create_symlink(dir.file("target.txt"), dir.file("link.txt"));
  write_file_atomically(dir.file("link.txt"), "new");
  EXPECT_TRUE(fs::is_symlink(dir.file("link.txt")));
  EXPECT_EQ(slurp(dir.file("target.txt")), "new");
}

// A full disk: the write fails, and the error names the file the user asked for.
TEST(OutputFiles, AWriteToAFullDiskFailsNamingTheFile) {
  if (!have_dev_full()) GTEST_SKIP() << "no /dev/full here";
  TempDir dir;
  fs::create_symlink("/dev/full", dir.file("metrics.json"));
  const std::string e = output_error([&] { write_file_atomically(dir.file("metrics.json"), "{}\n"); });
  EXPECT_EQ(e.rfind(dir.file("metrics.json") + ": cannot write: ", 0), 0u) << e;
  EXPECT_NE(e.find("No space left on device"), std::string::npos) << e;

  fs::create_symlink("/dev/full", dir.file("frames.csv"));
  AppendedFile csv(dir.file("frames.csv"));
  const std::string a = output_error([&] { csv.append("index,timestamp\n"); });
  EXPECT_EQ(a.rfind(dir.file("frames.csv") + ": cannot write: ", 0), 0u) << a;
}

TEST(OutputFiles, AFolderThatCannotTakeTheFileIsNamed) {
  TempDir dir;
  fs::create_directories(dir.file("map.ply"));
  std::string e = output_error([&] { write_file_atomically(dir.file("map.ply"), "ply\n"); });
  EXPECT_EQ(e, dir.file("map.ply") + ": cannot write: it is a directory");
  e = output_error([&] { write_file_atomically(dir.file("missing/trajectory.txt"), "#\n"); });
  EXPECT_EQ(e.rfind(dir.file("missing/trajectory.txt") + ": cannot write: ", 0), 0u) << e;
}

TEST(OutputFiles, AnAppendedFileHoldsEachRowOnceAppended) {
  TempDir dir;
  AppendedFile csv(dir.file("frames.csv"));
  csv.append("index\n");
  csv.append("0\n");
  // Read while still open, as after a kill: the rows are there.
  EXPECT_EQ(slurp(dir.file("frames.csv")), "index\n0\n");
  csv.close();
  csv.close();  // idempotent
  EXPECT_NE(output_error([&] { csv.append("1\n"); }).find("the file is closed"), std::string::npos);
}

TEST(OutputFiles, ASecondRunIntoTheFolderIsRefusedUnlessForced) {
  TempDir dir;
  auto first = std::make_unique<OutputFolderLock>(dir.path.string(), false);
  EXPECT_TRUE(first->held());
  const std::string e = output_error([&] { OutputFolderLock second(dir.path.string(), false); });
  EXPECT_NE(e.find("another run is writing into this folder"), std::string::npos) << e;
  EXPECT_NE(e.find("--force"), std::string::npos) << e;
  {
    const OutputFolderLock forced(dir.path.string(), true);
    EXPECT_FALSE(forced.held());
  }
  first.reset();  // the first run ends: its lock goes with it
  const OutputFolderLock again(dir.path.string(), false);
  EXPECT_TRUE(again.held());
}

// The first SIGINT is a request the run reads; it gives the signals their
// default action back, so that the second one ends the process at once.
TEST(StopSignals, TheFirstSignalIsRecordedAndTheSecondIsLeftToTheDefault) {
  struct sigaction before {};
  sigaction(SIGINT, nullptr, &before);
  {
    const StopSignals signals;
    EXPECT_EQ(signals.received().load(), 0);
    std::raise(SIGINT);
    EXPECT_EQ(signals.received().load(), SIGINT);
    struct sigaction now {};
    sigaction(SIGINT, nullptr, &now);
    EXPECT_EQ(now.sa_handler, SIG_DFL);
    sigaction(SIGTERM, nullptr, &now);
    EXPECT_EQ(now.sa_handler, SIG_DFL);
  }
  struct sigaction after {};
  sigaction(SIGINT, nullptr, &after);
  EXPECT_EQ(after.sa_handler, before.sa_handler);  // put back as it was
  EXPECT_DEATH(
      {
        const StopSignals signals;
        std::raise(SIGTERM);
        std::raise(SIGTERM);
        std::_Exit(0);
      },
      "");
}
