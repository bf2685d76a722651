// The ABI 1.x rule as this host applies it to real .so files: tables of the
// first published size, of a newer minor, and the tables and calls it must
// refuse or contain, each with a message naming the file.
#include <gtest/gtest.h>

#include <cstring>
#include <vector>

#include "aie/host/enhancement_chain.hpp"
#include "aie/sdk/abi.hpp"
#include "aie/sdk/testing.hpp"
#include "test_helpers.hpp"

using namespace aie::host;
using aie::test::fixture;
using aie::test::load_error;

namespace {

std::string abi_fixture(const std::string& name) { return fixture("abi/" + name + ".so"); }


cv::Mat gradient() {
  cv::Mat img(40, 60, CV_8UC3);
  for (int y = 0; y < img.rows; ++y)
    for (int x = 0; x < img.cols; ++x) img.at<cv::Vec3b>(y, x) = cv::Vec3b(x * 4, y * 6, 100);
  return img;
}

double metric(const aie::v1::EnhancerMetrics& m, const std::string& name) {
  for (const auto& v : m.values())
    if (v.name() == name) return v.value();
  ADD_FAILURE() << "no metric " << name;
  return -1;
}

// The error of one enhance call of the plugin in `path`, "" when it succeeded.
std::string enhance_error(const std::string& path) {
  Enhancer e(PluginLibrary::load(path));
  cv::Mat out;
  const FrameContext frame;
  try {
    e.enhance(gradient(), out, {}, &frame);
  } catch (const PluginError& err) {
    return err.what();
  }
  return "";
}

}  // namespace

TEST(Abi10Plugin, BuiltAgainstTheFrozen10HeaderLoadsAndRunsOnThisHost) {
  auto lib = PluginLibrary::load(abi_fixture("abi_1_0"));
  EXPECT_EQ(lib->table_size(), AIE_PLUGIN_SIZE_1_0);
  EXPECT_EQ(lib->abi_minor(), 0u);
  EXPECT_EQ(lib->declared_flags(), 0u);
  // Nothing declared: run as stateful, one instance, frames in order.
  EXPECT_EQ(lib->flags(), AIE_FLAG_STATEFUL_IN_ORDER);
  EXPECT_FALSE(lib->stateless());
  EXPECT_EQ(lib->table().create_with_host, nullptr);
  EXPECT_EQ(lib->table().enhance_frame, nullptr);

  // In a chain, which has a frame for every call: the 1.0 call is used.
  auto reg = PluginRegistry::discover({{}, false, false});
  reg.add_path(abi_fixture("abi_1_0"));
  auto m = parse_mission("enhancers { plugin: \"abi_1_0\" }\n"
                         "fixed_plan { stages { step { plugin: \"abi_1_0\" } } }\n",
                         "abi_1_0.pbtxt");
  validate_mission(m, reg);
  EnhancementChain chain(m, reg);
  const cv::Mat in = gradient();
  for (int frame = 0; frame < 2; ++frame) {
    auto r = chain.process(in, frame, 0.1 * frame);
    ASSERT_FALSE(r.failed) << r.error;
    cv::Mat expected;
    cv::subtract(cv::Scalar::all(255), in, expected);
    EXPECT_EQ(cv::norm(r.image, expected, cv::NORM_INF), 0.0);
    EXPECT_EQ(metric(r.steps[0].metrics, "calls"), frame + 1);
  }
}

TEST(FutureMinorPlugin, ALargerTableLoadsAndItsKnownFieldsAreUsed) {
  auto lib = PluginLibrary::load(abi_fixture("abi_future_minor"));
  EXPECT_GT(lib->table_size(), sizeof(aie_plugin));
  EXPECT_EQ(lib->abi_minor(), AIE_ABI_MINOR + 1);
  EXPECT_TRUE(lib->stateless());
  Enhancer e(lib);
  cv::Mat out;
  FrameContext frame;
  frame.index = 12;
  const auto m = e.enhance(gradient(), out, {}, &frame);
  // The 1.1 call, with the frame.
  EXPECT_EQ(metric(m, "frame_index"), 12.0);
}

TEST(ReadTable, FieldsBeyondTheTablesSizeAreAbsentWhateverLiesThere) {
  // A real 1.0 table followed by bytes that are not part of it.
  auto lib = PluginLibrary::load(abi_fixture("abi_1_0"));
  std::vector<unsigned char> memory(sizeof(aie_plugin), 0xab);
  std::memcpy(memory.data(), &lib->table(), AIE_PLUGIN_SIZE_1_0);
  aie_plugin copy;
  ASSERT_EQ(aie::sdk::read_table(reinterpret_cast<const aie_plugin*>(memory.data()), copy), "");
  EXPECT_EQ(copy.abi_minor, 0u);
  EXPECT_EQ(copy.flags, 0u);
  EXPECT_EQ(copy.create_with_host, nullptr);
  EXPECT_EQ(copy.enhance_frame, nullptr);
  EXPECT_NE(copy.enhance, nullptr);
}

TEST(BadTable, EachIsRefusedWithTheFileAndTheReason) {
  const std::pair<const char*, const char*> cases[] = {
      {"abi_small_table", "bytes, smaller than the 96 bytes of ABI 1.0"},
      {"abi_unknown_flag", "declares flags 0x80 that this host (ABI 1.1) does not know"},
      {"abi_contradictory_flags", "declares itself both stateless and stateful_in_order"},
      {"abi_parallel_not_stateless", "declares parallel_safe without stateless"},
  };
  for (const auto& [name, reason] : cases) {
    const std::string path = abi_fixture(name);
    const std::string msg = load_error(path);
    EXPECT_EQ(msg.rfind(path + ": ", 0), 0u) << msg;
    EXPECT_NE(msg.find(reason), std::string::npos) << msg;
  }
  // Another major (tests/host/fixtures/wrong_abi.c).
  const std::string msg = load_error(fixture("broken/wrong_abi.so"));
  EXPECT_NE(msg.find("plugin ABI version 99, this host speaks ABI version 1 (1.1)"), std::string::npos) << msg;
}

TEST(BadCall, APluginThatThrowsThroughTheAbiFailsItsCallNotTheHost) {
  const std::string path = abi_fixture("throws_raw");
  const std::string msg = enhance_error(path);
  EXPECT_NE(msg.find("plugin 'throws_raw': enhance let an exception out through the C ABI: an exception let out of "
                     "enhance (file " + path + ")"),
            std::string::npos)
      << msg;

  // In a chain it costs the frame, which passes through untouched.
  auto reg = PluginRegistry::discover({{}, false, false});
  reg.add_path(path);
  auto m = parse_mission("enhancers { plugin: \"throws_raw\" }\n"
                         "fixed_plan { stages { step { plugin: \"throws_raw\" } } }\n",
                         "throws.pbtxt");
  EnhancementChain chain(m, reg);
  const cv::Mat in = gradient();
  auto r = chain.process(in, 0, 0.0);
  EXPECT_TRUE(r.failed);
  EXPECT_NE(r.error.find(path), std::string::npos) << r.error;
  EXPECT_EQ(cv::norm(r.image, in, cv::NORM_INF), 0.0);
}

TEST(BadCall, AnOutputViewResizedOrRepointedIsAFailedCall) {
  std::string path = abi_fixture("abi_resizes_output");
  std::string msg = enhance_error(path);
  EXPECT_NE(msg.find("enhance resized its output to 30x40 (the frame is 60x40) (file " + path + ")"), std::string::npos)
      << msg;
  path = abi_fixture("abi_repoints_output");
  msg = enhance_error(path);
  EXPECT_NE(msg.find("enhance pointed its output at other memory than the host's buffer (file " + path + ")"),
            std::string::npos)
      << msg;
}

// The SDK's test harness (what plugin authors test with) refuses and
// contains exactly what the host does.
TEST(SdkHarness, RefusesTheTablesTheHostRefuses) {
  for (const char* name : {"abi_small_table", "abi_unknown_flag", "abi_contradictory_flags"}) {
    const std::string path = abi_fixture(name);
    const aie::sdk::testing::Plugin plugin(path);
    EXPECT_FALSE(plugin.ok()) << name;
    EXPECT_EQ(plugin.error(), load_error(path));
  }
  EXPECT_TRUE(aie::sdk::testing::Plugin(abi_fixture("abi_1_0")).ok());
  EXPECT_TRUE(aie::sdk::testing::Plugin(abi_fixture("abi_future_minor")).ok());
}

TEST(SdkHarness, ReportsAChangedOutputViewAndCollectsTheLog) {
  aie::sdk::testing::Plugin resizes(abi_fixture("abi_resizes_output"));
  auto r = resizes.instance().enhance(gradient(), {}, aie::sdk::testing::frame(0));
  EXPECT_EQ(r.status, AIE_ERR_INTERNAL);
  EXPECT_NE(r.error.find("changed the output view"), std::string::npos) << r.error;

  aie::sdk::testing::Plugin invert(fixture("test_invert.so"));
  auto inst = invert.instance(aie::sdk::testing::params({aie::sdk::testing::flag("log_calls", true)}));
  ASSERT_TRUE(inst.ok()) << inst.error();
  auto ok = inst.enhance(gradient(), {}, aie::sdk::testing::frame(9, 0.45, 3));
  ASSERT_EQ(ok.status, AIE_OK) << ok.error;
  EXPECT_EQ(ok.metrics["frame_index"], 9.0);
  EXPECT_EQ(ok.metrics["run_id"], 3.0);
  ASSERT_EQ(invert.log().size(), 1u);
  EXPECT_EQ(invert.log()[0].message, "call 1 on frame 9");
}
