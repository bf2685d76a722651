// The enhancement chain in a child process: a plugin that crashes, aborts,
// exits or overruns the per-frame limit costs that frame only, named with
// the plugin and the frame; the child is restarted and later frames are
// enhanced again; under strict the failure is a PluginError.
#include <gtest/gtest.h>

#include <opencv2/core.hpp>

#include "aie/host/enhancement_chain.hpp"
#include "aie/isolation/isolated_chain.hpp"
#include "test_helpers.hpp"

using aie::host::PluginError;
using aie::isolation::IsolatedChain;
using aie::test::fixture;
using aie::test::TempDir;

namespace {

cv::Mat frame_image(int i) {
  cv::Mat img(48, 64, CV_8UC3);
  cv::randu(img, cv::Scalar::all(0), cv::Scalar::all(256));
  img.at<cv::Vec3b>(0, 0) = cv::Vec3b(static_cast<uchar>(i), 0, 0);
  return img;
}

// A mission running one plugin of tests/host/fixtures/bad on every frame.
std::string bad_mission(const TempDir& t, const std::string& plugin, const std::string& params) {
  return t.write("m.pbtxt", "name: \"contained\"\nplugin_dirs: \"" + fixture("bad") + "\"\nenhancers { plugin: \"" +
                                plugin + "\" " + params + " }\nfixed_plan { stages { step { plugin: \"" + plugin +
                                "\" } } }\n");
}

bool same(const cv::Mat& a, const cv::Mat& b) {
  return a.size() == b.size() && a.type() == b.type() && cv::norm(a, b, cv::NORM_INF) == 0;
}

struct Case {
  const char* plugin;
  const char* params;
  const char* what;  // in the failure message
};

}  // namespace

class Contained : public ::testing::TestWithParam<Case> {};

TEST_P(Contained, TheFailingFrameGoesThroughUnenhancedAndTheRunGoesOn) {
  const Case c = GetParam();
  TempDir t;
  IsolatedChain::Options o;
  o.mission = bad_mission(t, c.plugin, std::string("params { name: \"fail_on\" integer: 2 } ") + c.params);
  o.frame_timeout_s = 0.5;
  IsolatedChain chain(o);
  const pid_t first_child = chain.child_pid();
  for (int i = 0; i < 5; ++i) {
    const cv::Mat in = frame_image(i);
    const auto r = chain.process(in, static_cast<uint64_t>(i), 0.1 * i);
    ASSERT_TRUE(same(r.image, in)) << "frame " << i;  // the copy plugin's output, or the input itself
    if (i != 2) {
      EXPECT_FALSE(r.failed) << "frame " << i << ": " << r.error;
      EXPECT_EQ(r.chain, c.plugin);
      ASSERT_EQ(r.steps.size(), 1u);
      EXPECT_NE(r.image.data, in.data) << "frame " << i << " was enhanced in the child";
      continue;
    }
    EXPECT_TRUE(r.failed);
    EXPECT_NE(r.error.find(std::string("plugin '") + c.plugin + "'"), std::string::npos) << r.error;
    EXPECT_NE(r.error.find("on frame 2"), std::string::npos) << r.error;
    EXPECT_NE(r.error.find(c.what), std::string::npos) << r.error;
  }
  EXPECT_EQ(chain.restarts(), 1);
  EXPECT_NE(chain.child_pid(), first_child);
  ASSERT_EQ(chain.contained_failures().size(), 1u);
  EXPECT_EQ(chain.contained_failures().at(c.plugin), 1);
}

INSTANTIATE_TEST_SUITE_P(BadPlugins, Contained,
                         ::testing::Values(Case{"bad_segfault", "", "SIGSEGV"}, Case{"bad_abort", "", "SIGABRT"},
                                           Case{"bad_exit", "", "exit(0)"},
                                           Case{"bad_sleep", "params { name: \"sleep_s\" number: 5 }",
                                                "0.5 s per-frame limit"}),
                         [](const auto& info) { return std::string(info.param.plugin); });

TEST(IsolatedChain, UnderStrictAFailureIsAnErrorNamingThePluginAndTheFrame) {
  TempDir t;
  IsolatedChain::Options o;
  o.mission = bad_mission(t, "bad_segfault", "params { name: \"fail_on\" integer: 1 }");
  o.strict = true;
  IsolatedChain chain(o);
  EXPECT_FALSE(chain.process(frame_image(0), 0, 0).failed);
  try {
    chain.process(frame_image(1), 1, 0.1);
    FAIL() << "no error";
  } catch (const PluginError& e) {
    EXPECT_NE(std::string(e.what()).find("frame 1: plugin 'bad_segfault' crashed"), std::string::npos) << e.what();
  }
}

TEST(IsolatedChain, GivesWhatTheInProcessChainGives) {
  TempDir t;
  const std::string mission =
      t.write("m.pbtxt", "name: \"same\"\nplugin_dirs: \"" + std::string(AIE_FIXTURE_DIR) +
                             "\"\nenhancers { plugin: \"test_invert\" params { name: \"amount\" number: 0.7 } }\n"
                             "fixed_plan { stages { step { plugin: \"test_invert\" } } }\n");
  IsolatedChain::Options o;
  o.mission = mission;
  IsolatedChain isolated(o);
  const auto m = aie::host::load_mission(mission);
  const auto reg = aie::host::PluginRegistry::discover({{AIE_FIXTURE_DIR}, false, false});
  aie::host::EnhancementChain local(m, reg, aie::host::EnhancementChain::Options{false, 1});
  for (int i = 0; i < 3; ++i) {
    const cv::Mat in = frame_image(i);
    const auto a = isolated.process(in, static_cast<uint64_t>(i), 0.5 * i);
    const auto b = local.process(in, static_cast<uint64_t>(i), 0.5 * i);
    EXPECT_TRUE(same(a.image, b.image));
    EXPECT_EQ(a.chain, b.chain);
    ASSERT_EQ(a.steps.size(), 1u);
    EXPECT_EQ(a.steps[0].metrics.SerializeAsString(), b.steps[0].metrics.SerializeAsString());
  }
  // A gray frame is converted as the in-process chain converts it.
  cv::Mat gray(30, 40, CV_8UC1, cv::Scalar(77));
  EXPECT_TRUE(same(isolated.process(gray, 3, 2).image, local.process(gray, 3, 2).image));
  // A frame larger than the shared region restarts the child with a larger one; not a failure.
  cv::Mat big(600, 900, CV_8UC3, cv::Scalar(10, 20, 30));
  const auto r = isolated.process(big, 4, 2.5);
  EXPECT_FALSE(r.failed) << r.error;
  EXPECT_TRUE(same(r.image, local.process(big, 4, 2.5).image));
  EXPECT_EQ(isolated.restarts(), 0);
}

TEST(IsolatedChain, AChainThatCannotBeBuiltIsRefusedWithTheChildsMessage) {
  TempDir t;
  IsolatedChain::Options o;
  o.mission = bad_mission(t, "bad_exit", "params { name: \"fail_on\" integer: -5 }");
  try {
    IsolatedChain chain(o);
    FAIL() << "no error";
  } catch (const PluginError& e) {
    EXPECT_NE(std::string(e.what()).find("fail_on"), std::string::npos) << e.what();
  }
}
