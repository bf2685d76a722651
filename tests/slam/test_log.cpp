// The SLAM core's log: the level the host sets filters lines, and the sink
// gets whole lines from the tracking and local-mapping threads at once.
#include <gtest/gtest.h>

#include <string>
#include <thread>
#include <utility>
#include <vector>

#include "aie/slam/log.hpp"

namespace aie::slam {
namespace {

// Collects the lines and puts the process-wide level and sink back afterwards.
class LogTest : public ::testing::Test {
 protected:
  void SetUp() override {
    saved_level_ = log::level();
    log::set_sink([this](log::Level level, const std::string& line) { lines_.emplace_back(level, line); });
  }
  void TearDown() override {
    log::set_sink({});
    log::set_level(saved_level_);
  }
  std::vector<std::pair<log::Level, std::string>> lines_;  // the sink's calls are serialised

 private:
  log::Level saved_level_ = log::Level::warn;
};

TEST_F(LogTest, LinesBelowTheLevelAreDropped) {
  log::set_level(log::Level::info);
  EXPECT_FALSE(log::enabled(log::Level::debug));
  EXPECT_TRUE(log::enabled(log::Level::info));
  log::write(log::Level::trace, "trace line");
  log::write(log::Level::debug, "debug line");
  log::writef(log::Level::info, "frame %d: %s", 7, "tracked");
  log::write(log::Level::error, "error line");
  ASSERT_EQ(lines_.size(), 2u);
  EXPECT_EQ(lines_[0], std::make_pair(log::Level::info, std::string("frame 7: tracked")));
  EXPECT_EQ(lines_[1].first, log::Level::error);

  log::set_level(log::Level::off);
  log::write(log::Level::error, "dropped");
  EXPECT_FALSE(log::enabled(log::Level::error));
  log::set_level(log::Level::trace);
  log::write(log::Level::off, "not a level to write at");
  EXPECT_EQ(lines_.size(), 2u);
  log::write(log::Level::trace, "kept");
  EXPECT_EQ(lines_.size(), 3u);
}

TEST_F(LogTest, AWrittenLineIsFormattedInFull) {
  log::set_level(log::Level::debug);
  const std::string long_word(1000, 'x');
  log::writef(log::Level::debug, "%s %.2f", long_word.c_str(), 0.5);
  ASSERT_EQ(lines_.size(), 1u);
  EXPECT_EQ(lines_[0].second, long_word + " 0.50");
}

// Two threads write at once: every line arrives whole, none is lost.
TEST_F(LogTest, TheSinkGetsEveryLineOfTwoThreads) {
  log::set_level(log::Level::debug);
  constexpr int kLines = 2000;
  auto writer = [](const char* name) {
    for (int i = 0; i < kLines; ++i) log::writef(log::Level::debug, "%s line %d", name, i);
  };
  std::thread tracking(writer, "tracking");
  std::thread mapping(writer, "mapping");
  tracking.join();
  mapping.join();
  ASSERT_EQ(lines_.size(), 2u * kLines);
  int next_tracking = 0, next_mapping = 0;
  for (const auto& [level, line] : lines_) {
    if (line == "tracking line " + std::to_string(next_tracking))
      ++next_tracking;
    else if (line == "mapping line " + std::to_string(next_mapping))
      ++next_mapping;
    else
      ADD_FAILURE() << "unexpected or out-of-order line '" << line << "'";
  }
  EXPECT_EQ(next_tracking, kLines);
  EXPECT_EQ(next_mapping, kLines);
}

TEST_F(LogTest, WithoutASinkLinesGoToStderrWithTheirLevel) {
  log::set_sink({});
  log::set_level(log::Level::debug);
  testing::internal::CaptureStderr();
  log::write(log::Level::debug, "local BA kf 3");
  log::write(log::Level::warn, "a warning");
  EXPECT_EQ(testing::internal::GetCapturedStderr(), "[slam debug] local BA kf 3\n[slam warn] a warning\n");
  EXPECT_TRUE(lines_.empty());
}

TEST(LogLevel, NamesParseBackAndOthersAreRefused) {
  for (log::Level l : {log::Level::trace, log::Level::debug, log::Level::info, log::Level::warn, log::Level::error,
                       log::Level::off})
    EXPECT_EQ(log::parse_level(log::to_string(l)), l);
  EXPECT_FALSE(log::parse_level("bogus").has_value());
  EXPECT_FALSE(log::parse_level("DEBUG").has_value());
  EXPECT_FALSE(log::parse_level("").has_value());
}

}  // namespace
}  // namespace aie::slam
