// Discovery reads plugins in a scanning subprocess: a plugin whose
// initialiser throws is a rejection naming its file, nothing is loaded in
// this process until asked for by name, and the scan cache is used, refreshed
// when a file changes and rebuilt when corrupt.
#include <gtest/gtest.h>
#include <sys/stat.h>

#include <fstream>
#include <sstream>

#include <boost/filesystem.hpp>

#include "aie/host/plugin_registry.hpp"
#include "test_helpers.hpp"

using namespace aie::host;
using aie::test::fixture;
using aie::test::TempDir;
namespace fs = boost::filesystem;

namespace {

PluginRegistry discover_bad(const std::string& cache) {
  PluginRegistry::ScanOptions s;
  s.cache_file = cache;
  return PluginRegistry::discover({{fixture("bad")}, false, false}, s);
}

std::string read_text(const std::string& path) {
  std::ifstream in(path);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

}  // namespace

TEST(PluginScan, AThrowingInitialiserIsRefusedNamingTheFileAndTheRestIsListed) {
  const auto reg = discover_bad("");
  ASSERT_EQ(reg.rejections().size(), 1u);
  EXPECT_EQ(reg.rejections()[0].path, fs::canonical(fixture("bad/bad_init_throws.so")).string());
  EXPECT_NE(reg.rejections()[0].reason.find("bad_init_throws.so"), std::string::npos) << reg.rejections()[0].reason;
  // The others misbehave only when called: their descriptors are fine.
  EXPECT_EQ(reg.available_names(), "bad_abort, bad_exit, bad_segfault, bad_sleep");
  EXPECT_EQ(reg.entry("bad_segfault")->kind(), AIE_KIND_ENHANCER);
  EXPECT_EQ(reg.entry("bad_segfault")->descriptor.params_size(), 2);
}

TEST(PluginScan, OnlyThePluginsAskedForAreLoadedInThisProcess) {
  const auto reg = discover_bad("");
  EXPECT_TRUE(reg.loaded_paths().empty());
  const auto lib = reg.get("bad_sleep", AIE_KIND_ENHANCER, "enhancer");
  EXPECT_EQ(lib->name(), "bad_sleep");
  ASSERT_EQ(reg.loaded_paths().size(), 1u);
  EXPECT_EQ(reg.loaded_paths()[0], fs::canonical(fixture("bad/bad_sleep.so")).string());
  // A wrong slot is refused from the scan alone.
  EXPECT_THROW(reg.get("bad_abort", AIE_KIND_CLASSIFIER, "classifier"), PluginError);
  EXPECT_EQ(reg.loaded_paths().size(), 1u);
}

TEST(PluginScan, TheCacheIsUsedRefreshedWhenAFileChangesAndRebuiltWhenCorrupt) {
  TempDir t;
  fs::copy_file(fixture("test_invert.so"), t.file("test_invert.so"));
  const std::string cache = t.file("cache/plugins.cache");
  const PluginRegistry::Options o{{t.path.string()}, false, false};
  PluginRegistry::ScanOptions s;
  s.cache_file = cache;
  ASSERT_EQ(PluginRegistry::discover(o, s).available_names(), "test_invert");
  const std::string first = read_text(cache);
  ASSERT_NE(first.find("test_invert.so\t"), std::string::npos) << first;

  // A cached descriptor is believed while the file keeps its size and mtime:
  // mark the cached description and see it come back.
  aie::v1::PluginDescriptor d = PluginRegistry::discover(o, s).entry("test_invert")->descriptor;
  const std::string description = d.description();
  {
    auto hex = [](const std::string& b) {
      std::string h;
      const char* digits = "0123456789abcdef";
      for (unsigned char c : b) h += std::string{digits[c >> 4], digits[c & 15]};
      return h;
    };
    const std::string old_hex = hex(d.SerializeAsString());
    d.set_description("from the cache");
    std::string text = first;
    const size_t at = text.find(old_hex);
    ASSERT_NE(at, std::string::npos);
    text.replace(at, old_hex.size(), hex(d.SerializeAsString()));
    std::ofstream(cache, std::ios::trunc) << text;
  }
  EXPECT_EQ(PluginRegistry::discover(o, s).entry("test_invert")->descriptor.description(), "from the cache");

  // A new mtime is a new file: scanned again.
  fs::last_write_time(t.file("test_invert.so"), fs::last_write_time(t.file("test_invert.so")) - 100);
  EXPECT_EQ(PluginRegistry::discover(o, s).entry("test_invert")->descriptor.description(), description);

  // A corrupt cache is dropped and written anew.
  std::ofstream(cache, std::ios::trunc) << "garbage\n\x01\x02 not a cache\n";
  EXPECT_EQ(PluginRegistry::discover(o, s).entry("test_invert")->descriptor.description(), description);
  EXPECT_EQ(read_text(cache).rfind("aie-plugin-cache 2", 0), 0u);
  EXPECT_NE(read_text(cache).find("test_invert.so\t"), std::string::npos);
}

TEST(PluginScan, ARefusalIsCachedWithItsReason) {
  TempDir t;
  const std::string cache = t.file("plugins.cache");
  const auto first = discover_bad(cache);
  const auto again = discover_bad(cache);
  ASSERT_EQ(again.rejections().size(), 1u);
  EXPECT_EQ(again.rejections()[0].reason, first.rejections()[0].reason);
  EXPECT_NE(read_text(cache).find("refused\t"), std::string::npos);
}

// A scanner that cannot start (exit 127 while its own libraries are being
// rebuilt, here /bin/false) says nothing about the plugins: they are refused
// for this command only, and the next command with a working scanner lists
// them, instead of a cached refusal that outlives the cause.
TEST(PluginScan, AScannerThatCannotStartIsNotCachedAsTheFilesFault) {
  TempDir t;
  const std::string cache = t.file("plugins.cache");
  ::setenv("AIE_PLUGIN_SCANNER", "/bin/false", 1);
  const auto broken = discover_bad(cache);
  ::unsetenv("AIE_PLUGIN_SCANNER");
  ASSERT_EQ(broken.rejections().size(), 5u);  // every file, none blamed on its own
  for (const auto& r : broken.rejections())
    EXPECT_NE(r.reason.find("the plugin scanner /bin/false ended before it loaded the file"), std::string::npos) << r.reason;
  EXPECT_EQ(read_text(cache).find("refused\t"), std::string::npos) << read_text(cache);
  const auto fixed = discover_bad(cache);
  EXPECT_EQ(fixed.available_names(), "bad_abort, bad_exit, bad_segfault, bad_sleep");
  ASSERT_EQ(fixed.rejections().size(), 1u);
  EXPECT_NE(fixed.rejections()[0].path.find("bad_init_throws.so"), std::string::npos);
}
