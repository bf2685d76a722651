// Loading plugins as the host does, and refusing what is not a good plugin.
#include <dlfcn.h>
#include <gtest/gtest.h>

#include <thread>

#include <boost/filesystem.hpp>
#include <opencv2/core.hpp>

#include "aie/host/plugin_instance.hpp"
#include "aie/host/plugin_registry.hpp"
#include "test_helpers.hpp"

using namespace aie::host;
using aie::test::fixture;
using aie::test::load_error;
using aie::test::TempDir;
namespace fs = boost::filesystem;

namespace {


aie::v1::ParamSet params(std::initializer_list<std::pair<const char*, double>> kv) {
  aie::v1::ParamSet ps;
  for (auto& [k, v] : kv) {
    auto* p = ps.add_params();
    p->set_name(k);
    p->set_number(v);
  }
  return ps;
}

cv::Mat ramp_image() {
  cv::Mat img(48, 64, CV_8UC3);
  for (int y = 0; y < img.rows; ++y)
    for (int x = 0; x < img.cols; ++x) img.at<cv::Vec3b>(y, x) = cv::Vec3b(x * 3, y * 5, (x + y) % 256);
  return img;
}

}  // namespace

TEST(PluginLibrary, LoadsAGoodPluginAndReadsItsDescriptor) {
  auto lib = PluginLibrary::load(fixture("test_invert.so"));
  EXPECT_EQ(lib->name(), "test_invert");
  EXPECT_EQ(lib->kind(), AIE_KIND_ENHANCER);
  EXPECT_EQ(lib->descriptor().version(), "1.0.0");
  EXPECT_EQ(lib->descriptor().abi_version(), AIE_ABI_VERSION);
  ASSERT_EQ(lib->descriptor().params_size(), 3);
  EXPECT_EQ(lib->descriptor().params(0).name(), "amount");
  EXPECT_DOUBLE_EQ(lib->descriptor().params(0).max(), 1.0);
}

TEST(PluginLibrary, EnhancerRunsThroughTheAbi) {
  Enhancer e(PluginLibrary::load(fixture("test_invert.so")));
  const cv::Mat in = ramp_image();
  cv::Mat out;
  auto m = e.enhance(in, out);
  ASSERT_EQ(out.size(), in.size());
  cv::Mat expected = cv::Scalar::all(255) - in;
  EXPECT_EQ(cv::norm(out, expected, cv::NORM_INF), 0.0);
  ASSERT_GE(m.values_size(), 1);
  EXPECT_EQ(m.values(0).name(), "amount");
  // A per-call override applies to that call only.
  auto half = params({{"amount", 0.0}});
  e.enhance(in, out, half);
  EXPECT_EQ(cv::norm(out, in, cv::NORM_INF), 0.0);
  e.enhance(in, out);
  EXPECT_EQ(cv::norm(out, expected, cv::NORM_INF), 0.0);
}

TEST(PluginLibrary, RefusesWrongAbiWithBothVersions) {
  const std::string msg = load_error(fixture("broken/wrong_abi.so"));
  EXPECT_NE(msg.find("wrong_abi.so"), std::string::npos) << msg;
  EXPECT_NE(msg.find("plugin ABI version 99"), std::string::npos) << msg;
  EXPECT_NE(msg.find("host speaks ABI version " + std::to_string(AIE_ABI_VERSION)), std::string::npos) << msg;
}

TEST(PluginLibrary, RefusesALibraryWithoutTheEntrySymbol) {
  const std::string msg = load_error(fixture("broken/no_entry.so"));
  EXPECT_NE(msg.find("no_entry.so"), std::string::npos) << msg;
  EXPECT_NE(msg.find("no 'aie_plugin_entry' symbol"), std::string::npos) << msg;
}

TEST(PluginLibrary, RefusesAnUnresolvedSymbolAtLoadWithTheLoadersMessage) {
  const std::string msg = load_error(fixture("broken/unresolved.so"));
  EXPECT_NE(msg.find("unresolved.so: cannot load shared library"), std::string::npos) << msg;
  EXPECT_NE(msg.find("undefined symbol: aie_missing_function"), std::string::npos) << msg;
}

TEST(PluginLibrary, RefusesAPlainSharedLibrary) {
  // Our own Protobuf contracts library: a real .so, but no plugin.
  const std::string path = std::string(AIE_BINARY_DIR) + "/lib/libaie_proto.so";
  ASSERT_TRUE(fs::exists(path));
  const std::string msg = load_error(path);
  EXPECT_NE(msg.find("libaie_proto.so: not an AIE plugin"), std::string::npos) << msg;
}

TEST(PluginLibrary, RefusesATextFileNamedSo) {
  TempDir dir;
  const std::string path = dir.write("fake.so", "this is not a library\n");
  const std::string msg = load_error(path);
  EXPECT_NE(msg.find(path + ": not a shared library"), std::string::npos) << msg;
}

TEST(PluginLibrary, RefusesAMissingPath) {
  const std::string msg = load_error("/nonexistent/dir/plugin.so");
  EXPECT_NE(msg.find("/nonexistent/dir/plugin.so: plugin file does not exist"), std::string::npos) << msg;
}

TEST(PluginInstance, RefusesOutOfRangeAndUnknownParametersAtCreate) {
  auto lib = PluginLibrary::load(fixture("test_invert.so"));
  try {
    Enhancer e(lib, params({{"amount", 2.0}}));
    FAIL() << "created with amount = 2";
  } catch (const PluginError& e) {
    EXPECT_NE(std::string(e.what()).find("'amount' = 2 is outside its range [0, 1]"), std::string::npos) << e.what();
  }
  try {
    Enhancer e(lib, params({{"strength", 0.5}}));
    FAIL() << "created with an unknown parameter";
  } catch (const PluginError& e) {
    EXPECT_NE(std::string(e.what()).find("unknown parameter 'strength'"), std::string::npos) << e.what();
  }
}

TEST(PluginInstance, AThrowingPluginYieldsAnErrorAndTheHostCarriesOn) {
  Enhancer e(PluginLibrary::load(fixture("test_invert.so")), params({{"throw_after", 1}}));
  const cv::Mat in = ramp_image();
  cv::Mat out;
  EXPECT_NO_THROW(e.enhance(in, out));
  try {
    e.enhance(in, out);
    FAIL() << "the second call should fail";
  } catch (const PluginError& err) {
    EXPECT_NE(std::string(err.what()).find("deliberate failure on call 1"), std::string::npos) << err.what();
    EXPECT_NE(std::string(err.what()).find("internal error"), std::string::npos) << err.what();
  }
  EXPECT_NO_THROW(e.enhance(in, out));
  EXPECT_EQ(cv::norm(out, cv::Scalar::all(255) - in, cv::NORM_INF), 0.0);
}

TEST(PluginInstance, RefusesUnsupportedImagesWithoutCrashing) {
  Enhancer e(PluginLibrary::load(fixture("test_invert.so")));
  cv::Mat out;
  cv::Mat bgra(8, 8, CV_8UC4, cv::Scalar::all(9));
  try {
    e.enhance(bgra, out);
    FAIL();
  } catch (const PluginError& err) {
    EXPECT_NE(std::string(err.what()).find("unsupported image"), std::string::npos) << err.what();
    EXPECT_NE(std::string(err.what()).find("bgra8"), std::string::npos) << err.what();
  }
  EXPECT_THROW(e.enhance(cv::Mat(), out), PluginError);
}

TEST(PluginInstance, TwoInstancesRunInTwoThreads) {
  auto lib = PluginLibrary::load(fixture("test_invert.so"));
  auto work = [&](double amount, bool* ok) {
    Enhancer e(lib, params({{"amount", amount}}));
    const cv::Mat in = ramp_image();
    cv::Mat expected;
    in.convertTo(expected, -1, 1.0 - 2.0 * amount, 255.0 * amount);
    *ok = true;
    for (int i = 0; i < 200; ++i) {
      cv::Mat out;
      e.enhance(in, out);
      *ok = *ok && cv::norm(out, expected, cv::NORM_INF) == 0.0;
    }
  };
  bool ok1 = false, ok2 = false;
  std::thread a(work, 1.0, &ok1), b(work, 0.25, &ok2);
  a.join();
  b.join();
  EXPECT_TRUE(ok1);
  EXPECT_TRUE(ok2);
}

TEST(PluginInstance, LibraryStaysLoadedWhileAnInstanceLives) {
  // A private copy, so no other test's handle keeps it loaded.
  TempDir dir;
  const std::string copy = dir.file("test_invert.so");
  fs::copy_file(fixture("test_invert.so"), copy);
  auto is_loaded = [&] {
    void* h = dlopen(copy.c_str(), RTLD_NOW | RTLD_NOLOAD);
    if (h) dlclose(h);
    return h != nullptr;
  };
  {
    std::unique_ptr<Enhancer> e;
    {
      auto reg = PluginRegistry::discover({{copy}, false, false});
      e = std::make_unique<Enhancer>(reg.get("test_invert"));
    }  // registry and its handle are gone
    EXPECT_TRUE(is_loaded());
    cv::Mat out;
    EXPECT_NO_THROW(e->enhance(ramp_image(), out));
  }
  EXPECT_FALSE(is_loaded());
}

TEST(PluginRegistry, DiscoversDirectoriesAndListsRejections) {
  auto reg = PluginRegistry::discover({{AIE_FIXTURE_DIR, std::string(AIE_FIXTURE_DIR) + "/broken"}, false, false});
  EXPECT_TRUE(reg.contains("test_invert"));
  EXPECT_TRUE(reg.contains("test_classifier"));
  EXPECT_TRUE(reg.contains("test_fusion"));
  ASSERT_EQ(reg.rejections().size(), 3u);
  EXPECT_NE(reg.rejections()[0].path.find("no_entry.so"), std::string::npos);
  EXPECT_NE(reg.rejections()[1].reason.find("undefined symbol"), std::string::npos);
  EXPECT_NE(reg.rejections()[2].reason.find("ABI version 99"), std::string::npos);
}

TEST(PluginRegistry, UnknownPluginListsThoseAvailable) {
  auto reg = PluginRegistry::discover({{AIE_FIXTURE_DIR}, false, false});
  try {
    reg.get("sharpen");
    FAIL();
  } catch (const PluginError& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find("plugin 'sharpen' not found"), std::string::npos) << msg;
    EXPECT_NE(msg.find("available: test_classifier, test_fusion, test_invert, test_invert_stateless"), std::string::npos) << msg;
  }
  try {
    reg.get("aquavisnet");
    FAIL();
  } catch (const PluginError& e) {
    EXPECT_NE(std::string(e.what()).find("not built or installed here"), std::string::npos) << e.what();
  }
}

// Two files of one folder declaring one name: neither is the obvious one.
TEST(PluginRegistry, TwoPluginsOfOneNameInOneFolderAreRefused) {
  TempDir a;
  fs::copy_file(fixture("test_invert.so"), a.file("test_invert.so"));
  fs::copy_file(fixture("test_invert.so"), a.file("renamed.so"));
  auto reg = PluginRegistry::discover({{a.path.string()}, false, false});
  EXPECT_FALSE(reg.contains("test_invert"));
  try {
    reg.get("test_invert");
    FAIL();
  } catch (const PluginError& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find("ambiguous"), std::string::npos) << msg;
    EXPECT_NE(msg.find(a.file("test_invert.so")), std::string::npos) << msg;
    EXPECT_NE(msg.find(a.file("renamed.so")), std::string::npos) << msg;
  }
}

// --plugin-path is searched before the built-in folders: its copy of a plugin
// is the one used, and the later copy is set aside as shadowed, not ambiguous.
TEST(PluginRegistry, AnEarlierSearchEntryShadowsALaterCopy) {
  TempDir a, b;
  fs::copy_file(fixture("test_invert.so"), a.file("mine.so"));
  fs::copy_file(fixture("test_invert.so"), b.file("test_invert.so"));
  auto reg = PluginRegistry::discover({{a.path.string(), b.path.string()}, false, false});
  ASSERT_TRUE(reg.contains("test_invert"));
  EXPECT_EQ(reg.get("test_invert")->path(), fs::canonical(a.file("mine.so")).string());
  ASSERT_EQ(reg.rejections().size(), 1u);
  EXPECT_EQ(reg.rejections()[0].path, fs::canonical(b.file("test_invert.so")).string());
  EXPECT_NE(reg.rejections()[0].reason.find("shadowed by plugin 'test_invert' in " +
                                            fs::canonical(a.file("mine.so")).string()),
            std::string::npos)
      << reg.rejections()[0].reason;
}

TEST(PluginRegistry, AKindThatDoesNotFitTheSlotIsRefused) {
  auto reg = PluginRegistry::discover({{AIE_FIXTURE_DIR}, false, false});
  try {
    reg.get("test_classifier", AIE_KIND_ENHANCER, "enhancer");
    FAIL();
  } catch (const PluginError& e) {
    EXPECT_NE(std::string(e.what()).find("is a classifier, but it is used as the enhancer"), std::string::npos)
        << e.what();
  }
}

TEST(PluginRegistry, ReadsTheEnvironmentVariable) {
  ::setenv("AIE_PLUGIN_PATH", (std::string("/nonexistent:") + AIE_FIXTURE_DIR).c_str(), 1);
  auto reg = PluginRegistry::discover({{}, true, false});
  ::unsetenv("AIE_PLUGIN_PATH");
  EXPECT_TRUE(reg.contains("test_invert"));
}
