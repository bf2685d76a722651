#include "aie/dataset/sequence.hpp"

#include <gtest/gtest.h>

#include <fstream>
#include <boost/filesystem.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>

#include <cstdio>
#include <string>
#include <vector>

using namespace aie::dataset;

namespace {

const std::string kData = std::string(AIE_SOURCE_DIR) + "/tests/fixtures/datasets/";

std::vector<Frame> read_all(SequenceReader& r) {
  std::vector<Frame> frames;
  Frame f;
  while (r.next(f)) frames.push_back(f);
  return frames;
}

std::string open_error(const std::string& path, const OpenOptions& o = {}) {
  try {
    open_sequence(path, o);
  } catch (const std::runtime_error& e) {
    return e.what();
  }
  return "";
}

OpenOptions quiet_options(std::vector<FrameIssue>* seen) {
  OpenOptions o;
  o.on_issue = [seen](const FrameIssue& i) { seen->push_back(i); };
  return o;
}

}  // namespace

TEST(Dataset, ReadsATumFolderWithGroundTruthAndCamera) {
  auto r = open_sequence(kData + "tum_small");
  EXPECT_EQ(r->format(), Format::tum);
  EXPECT_EQ(r->size(), 4u);
  const auto frames = read_all(*r);
  ASSERT_EQ(frames.size(), 4u);
  EXPECT_DOUBLE_EQ(frames[2].timestamp, 0.1);
  EXPECT_EQ(frames[3].index, 3);
  EXPECT_NE(frames[1].path.find("rgb/000001.png"), std::string::npos);
  EXPECT_EQ(frames[0].image.cols, 64);
  EXPECT_EQ(frames[0].image.type(), CV_8UC3);
  ASSERT_TRUE(r->has_groundtruth());
  EXPECT_EQ(r->groundtruth().size(), 4u);
  ASSERT_TRUE(r->camera().has_value());
  EXPECT_NEAR(r->camera()->fx, 61.5370616, 1e-6);
  EXPECT_DOUBLE_EQ(r->fps(), 20.0);
  EXPECT_TRUE(r->issues().empty());
}

TEST(Dataset, BrokenTumFramesAreReportedWithTheirPathAndSkipped) {
  std::vector<FrameIssue> seen;
  auto r = open_sequence(kData + "tum_broken", quiet_options(&seen));
  const auto frames = read_all(*r);
  ASSERT_EQ(frames.size(), 2u);
  ASSERT_EQ(seen.size(), 2u);
  EXPECT_EQ(seen[0].index, 2);
  EXPECT_NE(seen[0].path.find("000002.png"), std::string::npos);
  EXPECT_NE(seen[0].reason.find("corrupt"), std::string::npos);
  EXPECT_EQ(seen[1].index, 3);
  EXPECT_NE(seen[1].reason.find("not found"), std::string::npos);
  EXPECT_EQ(r->issues().size(), 2u);
  EXPECT_FALSE(r->has_groundtruth());
}

TEST(Dataset, BrokenFramesAreFatalWhenAsked) {
  OpenOptions o;
  o.skip_bad_frames = false;
  auto r = open_sequence(kData + "tum_broken", o);
  Frame f;
  ASSERT_TRUE(r->next(f));
  ASSERT_TRUE(r->next(f));
  try {
    r->next(f);
    FAIL() << "expected the corrupt frame to throw";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("000002.png"), std::string::npos) << e.what();
  }
}

TEST(Dataset, MalformedIndexNamesFileAndLine) {
  const std::string e = open_error(kData + "tum_bad_index");
  EXPECT_NE(e.find("rgb.txt:2"), std::string::npos) << e;
  EXPECT_NE(open_error(kData + "no_such_sequence").find("does not exist"), std::string::npos);
}

TEST(Dataset, ReadsEurocWithNanosecondStampsAndGroundTruth) {
  auto r = open_sequence(kData + "euroc_small");
  EXPECT_EQ(r->format(), Format::euroc);
  const auto frames = read_all(*r);
  ASSERT_EQ(frames.size(), 3u);
  EXPECT_NEAR(frames[1].timestamp - frames[0].timestamp, 0.05, 1e-6);
  EXPECT_NEAR(frames[0].timestamp, 1403636580.763555580, 1e-6);
  ASSERT_TRUE(r->has_groundtruth());
  EXPECT_EQ(r->groundtruth().size(), 2u);
  // The cam0 folder itself opens too.
  EXPECT_EQ(read_all(*open_sequence(kData + "euroc_small/mav0/cam0")).size(), 3u);
}

TEST(Dataset, ImageFolderNeedsAFrameRate) {
  const std::string e = open_error(kData + "image_folder");
  EXPECT_NE(e.find("frame rate"), std::string::npos) << e;
  OpenOptions o;
  o.fps = 4;
  auto r = open_sequence(kData + "image_folder", o);
  EXPECT_EQ(r->format(), Format::image_folder);
  const auto frames = read_all(*r);
  ASSERT_EQ(frames.size(), 3u);  // README.txt is not an image
  EXPECT_DOUBLE_EQ(frames[2].timestamp, 0.5);
  EXPECT_NE(frames[0].path.find("a.png"), std::string::npos);
}

TEST(Dataset, ImageFolderTakesFpsFromCameraYamlAndRejectsOddSizes) {
  std::vector<FrameIssue> seen;
  auto r = open_sequence(kData + "image_folder_mixed", quiet_options(&seen));
  EXPECT_DOUBLE_EQ(r->fps(), 20.0);  // from camera.yaml
  const auto frames = read_all(*r);
  ASSERT_EQ(frames.size(), 1u);
  ASSERT_EQ(seen.size(), 1u);
  EXPECT_NE(seen[0].reason.find("differs"), std::string::npos) << seen[0].reason;
}

TEST(Dataset, ReadsAVideoFile) {
  const std::string path = std::string(AIE_BINARY_DIR) + "/test_dataset_video.avi";
  {
    cv::VideoWriter w(path, cv::VideoWriter::fourcc('M', 'J', 'P', 'G'), 15.0, cv::Size(64, 48));
    if (!w.isOpened()) GTEST_SKIP() << "OpenCV cannot write MJPG/AVI here";
    for (int i = 0; i < 5; ++i) {
      cv::Mat img(48, 64, CV_8UC3, cv::Scalar(40 * i, 100, 200 - 30 * i));
      cv::circle(img, {10 + 8 * i, 24}, 5, cv::Scalar(255, 255, 255), -1);
      w.write(img);
    }
  }
  auto r = open_sequence(path);
  EXPECT_EQ(r->format(), Format::video);
  EXPECT_NEAR(r->fps(), 15.0, 1e-6);
  const auto frames = read_all(*r);
  ASSERT_EQ(frames.size(), 5u);
  EXPECT_NEAR(frames[3].timestamp, 0.2, 1e-9);
  EXPECT_EQ(frames[4].path, path + "#4");
  EXPECT_EQ(frames[0].image.cols, 64);
  EXPECT_FALSE(r->has_groundtruth());
  std::remove(path.c_str());
  const std::string bad = kData + "tum_small/rgb.txt";
  EXPECT_NE(open_error(bad).find("cannot be opened as a video"), std::string::npos) << open_error(bad);
}

// A video recorded with a ground truth beside it (as an ROV's video with its
// navigation log in TUM format) is evaluated like a TUM folder.
TEST(Dataset, AVideosGroundTruthIsTheGroundtruthTxtBesideIt) {
  namespace bfs = boost::filesystem;
  const bfs::path dir = bfs::temp_directory_path() / bfs::unique_path("aie-video-%%%%-%%%%");
  bfs::create_directories(dir);
  const std::string path = (dir / "video.avi").string();
  {
    cv::VideoWriter w(path, cv::VideoWriter::fourcc('M', 'J', 'P', 'G'), 10.0, cv::Size(64, 48));
    if (!w.isOpened()) GTEST_SKIP() << "OpenCV cannot write MJPG/AVI here";
    for (int i = 0; i < 3; ++i) w.write(cv::Mat(48, 64, CV_8UC3, cv::Scalar(40 * i, 100, 200)));
  }
  std::ofstream((dir / "groundtruth.txt").string()) << "0.0 0 0 0 0 0 0 1\n0.1 0.1 0 0 0 0 0 1\n0.2 0.2 0 0 0 0 0 1\n";
  auto r = open_sequence(path);
  ASSERT_TRUE(r->has_groundtruth());
  EXPECT_EQ(r->groundtruth_path(), (dir / "groundtruth.txt").string());
  EXPECT_EQ(r->groundtruth().size(), 3u);
  bfs::remove_all(dir);
}

TEST(Dataset, ListsImageFilesSortedAndOptionallyRecursively) {
  namespace bfs = boost::filesystem;
  const bfs::path dir = bfs::temp_directory_path() / bfs::unique_path("aie-list-%%%%-%%%%");
  bfs::create_directories(dir / "sub");
  const cv::Mat img(4, 4, CV_8UC3, cv::Scalar::all(7));
  for (const char* f : {"b.png", "a.JPG", "sub/c.png"}) cv::imwrite((dir / f).string(), img);
  std::FILE* txt = std::fopen((dir / "notes.txt").string().c_str(), "w");
  std::fputs("not an image\n", txt);
  std::fclose(txt);
  const auto flat = list_image_files(dir.string());
  ASSERT_EQ(flat.size(), 2u);
  EXPECT_EQ(bfs::path(flat[0]).filename().string(), "a.JPG");
  EXPECT_EQ(bfs::path(flat[1]).filename().string(), "b.png");
  EXPECT_EQ(list_image_files(dir.string(), true).size(), 3u);
  EXPECT_EQ(list_image_files((dir / "b.png").string()), std::vector<std::string>{(dir / "b.png").string()});
  try {
    list_image_files((dir / "missing").string());
    FAIL();
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("missing: no such file or directory"), std::string::npos) << e.what();
  }
  bfs::remove_all(dir);
}

// The run reads the camera file's other ORB-SLAM3 settings, so the reader
// says which file it took: the folder's, the override, or none.
TEST(Dataset, SaysWhichFileTheCameraCameFrom) {
  EXPECT_EQ(open_sequence(kData + "tum_small")->camera_path(), kData + "tum_small/camera.yaml");
  std::vector<FrameIssue> seen;
  EXPECT_EQ(open_sequence(kData + "image_folder_mixed", quiet_options(&seen))->camera_path(),
            kData + "image_folder_mixed/camera.yaml");
  OpenOptions o;
  o.camera_yaml = kData + "image_folder_mixed/camera.yaml";
  const auto euroc = open_sequence(kData + "euroc_small", o);
  ASSERT_TRUE(euroc->camera().has_value());
  EXPECT_EQ(euroc->camera_path(), o.camera_yaml);
  const auto plain = open_sequence(kData + "euroc_small");
  EXPECT_FALSE(plain->camera().has_value());
  EXPECT_EQ(plain->camera_path(), "");
}

namespace {

namespace bfs = boost::filesystem;

// A copy of a fixture folder with one of its files replaced by `text`;
// removed with the test process.
struct EditedCopy {
  bfs::path dir = bfs::temp_directory_path() / bfs::unique_path("aie-dataset-%%%%-%%%%");
  EditedCopy(const std::string& fixture, const std::string& file, const std::string& text) {
    bfs::create_directories(dir);
    for (bfs::recursive_directory_iterator it(kData + fixture), end; it != end; ++it) {
      const bfs::path to = dir / bfs::relative(it->path(), kData + fixture);
      if (bfs::is_directory(it->path()))
        bfs::create_directories(to);
      else
        bfs::copy_file(it->path(), to);
    }
    std::ofstream((dir / file).string(), std::ios::trunc) << text;
  }
  ~EditedCopy() {
    boost::system::error_code ec;
    bfs::remove_all(dir, ec);
  }
};

}  // namespace

// A repeated timestamp would stop the SLAM frames later without saying where:
// the loader refuses it, naming the index file, the line and the earlier line.
TEST(Dataset, RepeatedOrDecreasingTimestampsAreRefusedWithFileAndLine) {
  const EditedCopy tum("tum_small", "rgb.txt",
                       "# timestamp filename\n0.000000 rgb/000000.png\n0.050000 rgb/000001.png\n"
                       "0.050000 rgb/000002.png\n0.150000 rgb/000003.png\n");
  std::string e = open_error(tum.dir.string());
  EXPECT_NE(e.find("rgb.txt:4: timestamp 0.050000 repeats the previous frame's (line 3)"), std::string::npos) << e;

  const EditedCopy euroc("euroc_small", "mav0/cam0/data.csv",
                         "#timestamp [ns],filename\n1403636580763555580,1403636580763555580.png\n"
                         "1403636580863555580,1403636580763555581.png\n"
                         "1403636580813555580,1403636580763555582.png\n");
  e = open_error(euroc.dir.string());
  EXPECT_NE(e.find("data.csv:4: timestamp 1403636580813555580 is before the previous frame's (line 3)"),
            std::string::npos)
      << e;
}

// With the camera's size given, a first frame of another size is a bad frame
// like any later one, instead of the size the others are held to.
TEST(Dataset, EveryFrameTheFirstIncludedIsCheckedAgainstTheCamerasSize) {
  const EditedCopy tum("tum_small", "rgb.txt",
                       "0.000000 rgb/small.png\n0.050000 rgb/000001.png\n0.100000 rgb/000002.png\n");
  cv::imwrite((tum.dir / "rgb" / "small.png").string(), cv::Mat(24, 32, CV_8UC3, cv::Scalar::all(80)));
  std::vector<FrameIssue> seen;
  auto r = open_sequence(tum.dir.string(), quiet_options(&seen));
  r->expect_frame_size(64, 48, "camera.yaml");
  const auto frames = read_all(*r);
  ASSERT_EQ(frames.size(), 2u);
  EXPECT_EQ(frames[0].index, 1);
  ASSERT_EQ(seen.size(), 1u);
  EXPECT_EQ(seen[0].index, 0);
  EXPECT_NE(seen[0].reason.find("the frame is 32x24 but camera.yaml calibrates 64x48"), std::string::npos)
      << seen[0].reason;

  // Without it, the first frame sets the size and the right-sized ones are refused.
  seen.clear();
  EXPECT_EQ(read_all(*open_sequence(tum.dir.string(), quiet_options(&seen))).size(), 1u);
}

// Tools that load the images themselves (the benchmarks) get the same list and
// the same refusals as open_sequence, without reading a frame.
TEST(Dataset, TheTumListIsReadWithoutTheImagesAndRefusedTheSameWay) {
  const auto frames = read_tum_list(kData + "tum_small");
  ASSERT_EQ(frames.size(), 4u);
  EXPECT_DOUBLE_EQ(frames[2].timestamp, 0.1);
  EXPECT_NE(frames[1].path.find("tum_small/rgb/000001.png"), std::string::npos) << frames[1].path;

  const EditedCopy tum("tum_small", "rgb.txt", "0.000000 rgb/000000.png\n0.050000\n");
  try {
    read_tum_list(tum.dir.string());
    ADD_FAILURE() << "a line without a file name was accepted";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("rgb.txt:2: expected 'timestamp filename'"), std::string::npos) << e.what();
  }
}
