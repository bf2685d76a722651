// host/enhance_tables on small synthetic sets with the shipped clahe_sub and
// dcp_uti plugins: every method measures every readable image, the rows are
// the means of aie::metrics, and the tables print as `aie enhance-tables` does.
#include "aie/enhance_tables/enhance_tables.hpp"

#include <gtest/gtest.h>

#include <fstream>

#include <boost/filesystem.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "aie/metrics/metrics.hpp"

namespace fs = boost::filesystem;
using namespace aie::enhance_tables;

namespace {

struct TempDir {
  fs::path path = fs::temp_directory_path() / fs::unique_path("aie-enhance-tables-%%%%-%%%%");
  TempDir() { fs::create_directories(path); }
  ~TempDir() {
    boost::system::error_code ec;
    fs::remove_all(path, ec);
  }
};

aie::host::PluginRegistry shipped_plugins() {
  aie::host::PluginRegistry::Options o;
  o.extra_dirs = {AIE_PLUGIN_DIR};
  o.use_environment = false;
  return aie::host::PluginRegistry::discover(o);
}

// A textured scene: smoothed noise and a few discs.
cv::Mat scene(uint64_t seed) {
  cv::RNG rng(seed);
  cv::Mat noise(120, 160, CV_8UC3);
  rng.fill(noise, cv::RNG::UNIFORM, cv::Scalar::all(30), cv::Scalar::all(230));
  cv::Mat img;
  cv::GaussianBlur(noise, img, cv::Size(0, 0), 2.0);
  for (int i = 0; i < 6; ++i)
    cv::circle(img, {rng.uniform(0, 160), rng.uniform(0, 120)}, rng.uniform(5, 25),
               cv::Scalar(rng.uniform(40, 255), rng.uniform(40, 255), rng.uniform(40, 255)), cv::FILLED);
  return img;
}

cv::Mat dark(const cv::Mat& img) { return img * 0.15; }

cv::Mat hazy(const cv::Mat& img) {
  cv::Mat out;
  cv::addWeighted(img, 0.35, cv::Mat(img.size(), img.type(), cv::Scalar(170, 160, 110)), 0.65, 0, out);
  return out;
}

// `n` images made by `water` from scenes, and one file that is not an image.
fs::path write_set(const fs::path& dir, int n, cv::Mat (*water)(const cv::Mat&)) {
  fs::create_directories(dir);
  for (int i = 0; i < n; ++i)
    cv::imwrite((dir / ("im" + std::to_string(i) + ".png")).string(), water(scene(static_cast<uint64_t>(i + 1))));
  std::ofstream((dir / "zz_broken.png").string()) << "not an image";
  return dir;
}

}  // namespace

TEST(EnhanceTables, Table2MeasuresEveryReadableImageWithEveryMethod) {
  TempDir d;
  const fs::path set = write_set(d.path / "dark", 3, dark);
  size_t last_done = 0, last_total = 0;
  const Table t = low_light_table(shipped_plugins(), {set.string()}, 0, {}, 2.0, [&](size_t done, size_t total) {
    last_done = done;
    last_total = total;
  });
  EXPECT_EQ(t.id, "2");
  EXPECT_EQ(t.images, 3);
  ASSERT_EQ(t.unreadable.size(), 1u);
  EXPECT_EQ(fs::path(t.unreadable[0]).filename(), "zz_broken.png");
  EXPECT_EQ(last_done, 3u);
  EXPECT_EQ(last_total, 4u);
  ASSERT_EQ(t.methods.size(), 4u);
  for (const auto& m : t.methods) EXPECT_EQ(m.count, 3) << m.name;
  EXPECT_EQ(t.set_description, "4 images from " + set.string());

  // The originals' row is the mean of aie::metrics over the images as read.
  double uciqe = 0, uiqm = 0, brightness = 0;
  for (int i = 0; i < 3; ++i) {
    const auto q = aie::metrics::measure(cv::imread((set / ("im" + std::to_string(i) + ".png")).string()));
    uciqe += q.uciqe / 3;
    uiqm += q.uiqm / 3;
    brightness += q.brightness / 3;
  }
  EXPECT_NEAR(t.methods[0].mean_uciqe(), uciqe, 1e-9);
  EXPECT_NEAR(t.methods[0].mean_uiqm(), uiqm, 1e-9);
  EXPECT_NEAR(t.methods[0].mean_brightness(), brightness, 1e-9);
  // SUB-CLAHE lifts dark images; each method is measured on its own output.
  EXPECT_GT(t.methods[3].mean_brightness(), t.methods[0].mean_brightness() + 0.02);
  EXPECT_NE(t.methods[1].mean_uciqe(), t.methods[2].mean_uciqe());
}

TEST(EnhanceTables, Table3SetsPlainDcpApartFromDcpUti) {
  TempDir d;
  const fs::path a = write_set(d.path / "a", 3, hazy);
  const fs::path b = write_set(d.path / "b", 2, hazy);
  const Table t = turbid_table(shipped_plugins(), {a.string(), b.string()}, 2, {});
  EXPECT_EQ(t.id, "3");
  EXPECT_EQ(t.images, 4);  // two of each folder: im0, im1 of a, im0, im1 of b
  EXPECT_TRUE(t.unreadable.empty());
  EXPECT_EQ(t.set_description, "4 images from " + a.string() + " and 1 more folder(s)");
  ASSERT_EQ(t.methods.size(), 3u);
  for (const auto& m : t.methods) EXPECT_EQ(m.count, 4) << m.name;
  // Both dehaze (more colourful, higher contrast than the haze), and differ from each other.
  EXPECT_GT(t.methods[1].mean_uciqe(), t.methods[0].mean_uciqe());
  EXPECT_GT(t.methods[2].mean_uciqe(), t.methods[0].mean_uciqe());
  EXPECT_NE(t.methods[1].mean_uciqe(), t.methods[2].mean_uciqe());
}

TEST(EnhanceTables, PlainDcpIsDcpUtiWithoutItsChecksAndGain) {
  const auto ps = plain_dcp_params();
  ASSERT_EQ(ps.params_size(), 2);
  EXPECT_EQ(ps.params(0).name(), "chromatic_check");
  EXPECT_FALSE(ps.params(0).flag());
  EXPECT_EQ(ps.params(1).name(), "clarity");
  EXPECT_EQ(ps.params(1).number(), 0.0);
}

TEST(EnhanceTables, TheSharedDataFoldersAreThePapersSets) {
  const auto f = shared_data_folders("/data");
  EXPECT_EQ(f.low_light, (std::vector<std::string>{"/data/underwater/OceanDark2/images"}));
  EXPECT_EQ(f.turbid,
            (std::vector<std::string>{"/data/underwater/U45/raw_by_condition/haze", "/data/underwater/RUIE/UIQS/E"}));
}

TEST(EnhanceTables, AMissingFolderIsNamed) {
  try {
    collect_images({"/no/such/folder"}, 0);
    ADD_FAILURE() << "a missing folder was accepted";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("/no/such/folder"), std::string::npos) << e.what();
  }
}

TEST(EnhanceTables, TheTablePrintsBesideThePapersFiguresAndAsJson) {
  Table t;
  t.id = "2";
  t.title = "Table 2: test";
  t.set_description = "2 images from x";
  t.methods = {{"Original", 0.5, 2.0}, {"No figure", NAN, NAN}, {"Better", 0.6, 2.5}};
  t.methods[0].sum_uciqe = 1.0, t.methods[0].sum_uiqm = 4.0, t.methods[0].sum_brightness = 0.4, t.methods[0].count = 2;
  t.methods[2].sum_uciqe = 1.1, t.methods[2].sum_uiqm = 5.0, t.methods[2].sum_brightness = 0.6, t.methods[2].count = 2;
  const std::string text = format_table(t);
  EXPECT_EQ(text.rfind("\nTable 2: test\n2 images from x\nMethod", 0), 0u) << text;
  EXPECT_NE(text.find("Original                                         0.5000   2.0000      0.2000          0.5000      "
                      "2.0000\n"),
            std::string::npos)
      << text;
  EXPECT_NE(text.find("No figure                                        0.0000   0.0000      0.0000               -     "
                      "      -\n"),
            std::string::npos)
      << text;
  EXPECT_NE(text.find("Better vs original: UCIQE +10.00%, UIQM +25.00%\n"), std::string::npos) << text;

  const std::string json = json_records(t);
  EXPECT_EQ(json.substr(0, json.find('\n')),
            "{\"table\":\"2\",\"method\":\"Original\",\"images\":2,\"uciqe\":0.5,\"uiqm\":2,\"brightness\":0.2,"
            "\"paper_uciqe\":0.5,\"paper_uiqm\":2}");
  EXPECT_NE(json.find("\"method\":\"No figure\",\"images\":0,\"uciqe\":0,\"uiqm\":0,\"brightness\":0,"
                      "\"paper_uciqe\":null,\"paper_uiqm\":null}"),
            std::string::npos)
      << json;
}
