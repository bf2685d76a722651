#include "aie/sim/simulate.hpp"

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <boost/filesystem.hpp>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <iomanip>
#include <memory>
#include <sstream>
#include <stdexcept>

#include "aie/camera/pinhole_camera.hpp"
#include "aie/host/json.hpp"
#include "aie/sim/capture.hpp"
#include "aie/sim/renderer.hpp"
#include "random.hpp"

namespace fs = boost::filesystem;

namespace aie::sim {

namespace {

constexpr double kPi = 3.141592653589793;

std::ofstream open_out(const fs::path& p) {
  std::ofstream f(p.string());
  if (!f) throw std::runtime_error("simulate: cannot write " + p.string());
  f << std::setprecision(9);
  return f;
}

void write_png(const fs::path& p, const cv::Mat& img, int compression) {
  if (!cv::imwrite(p.string(), img, {cv::IMWRITE_PNG_COMPRESSION, compression}))
    throw std::runtime_error("simulate: cannot write image " + p.string());
}

camera::PinholeCamera make_camera(const SimulateOptions& o) {
  if (!(o.scale > 0.05 && o.scale <= 4))
    throw std::invalid_argument("simulate: scale must be in (0.05, 4]");
  camera::PinholeCamera cam = camera::paper_camera(o.distortion);
  cam.width = static_cast<int>(std::lround(640 * o.scale));
  cam.height = static_cast<int>(std::lround(480 * o.scale));
  // Pixel centres at integers: scale about the (-0.5, -0.5) corner.
  cam.fx *= o.scale;
  cam.fy *= o.scale;
  cam.cx = (cam.cx + 0.5) * o.scale - 0.5;
  cam.cy = (cam.cy + 0.5) * o.scale - 0.5;
  cam.fps = o.trajectory.fps;
  return cam;
}

void write_water_json(std::ostream& j, const WaterParams& w) {
  j << "{\"absorption_bgr\": [" << w.absorption[0] << ", " << w.absorption[1] << ", " << w.absorption[2]
    << "], \"scattering\": " << w.scattering << ", \"forward_fraction\": " << w.forward_fraction
    << ", \"forward_blur_px_per_m\": " << w.forward_blur_px_per_m << ", \"ambient_level\": "
    << w.ambient_level << ", \"lamp_power\": " << w.lamp_power << ", \"lamp_cone_exponent\": "
    << w.lamp_cone_exponent << ", \"lamp_tilt_deg\": " << w.lamp_tilt_deg << ", \"exposure\": "
    << w.exposure << ", \"noise_shot\": " << w.noise_shot << ", \"noise_read\": " << w.noise_read
    << ", \"snow_particles\": " << w.snow_particles << ", \"snow_brightness\": " << w.snow_brightness
    << "}";
}

void write_common_json(std::ostream& j, const SimulateOptions& o, const camera::PinholeCamera& cam) {
  const SceneOptions& s = o.scene;
  j << "  \"generator\": \"aie simulate\",\n"
    << "  \"seed\": " << o.seed << ",\n"
    << "  \"scene\": {\"length\": " << s.length << ", \"width\": " << s.width << ", \"depth\": " << s.depth
    << ", \"height_cell\": " << s.height_cell << ", \"texel\": " << s.texel << ", \"wall_texel\": "
    << s.wall_texel << ", \"coral_colonies\": " << s.coral_colonies << ", \"coral_max_height\": "
    << s.coral_max_height << ", \"texture\": " << aie::host::json_escape(s.texture_image) << "},\n"
    << "  \"camera\": {\"width\": " << cam.width << ", \"height\": " << cam.height << ", \"fx\": " << cam.fx
    << ", \"fy\": " << cam.fy << ", \"cx\": " << cam.cx << ", \"cy\": " << cam.cy << ", \"k1\": " << cam.k1
    << ", \"k2\": " << cam.k2 << ", \"p1\": " << cam.p1 << ", \"p2\": " << cam.p2 << ", \"k3\": " << cam.k3
    << ", \"fps\": " << cam.fps << "},\n"
    << "  \"distortion\": " << (o.distortion ? "true" : "false") << ",\n"
    << "  \"scale\": " << o.scale << ",\n";
}

void prepare_dir(const fs::path& dir) {
  boost::system::error_code ec;
  fs::create_directories(dir, ec);
  if (ec || !fs::is_directory(dir))
    throw std::runtime_error("simulate: cannot create folder " + dir.string() + ": " + ec.message());
}

// The noise's standard deviation sqrt(shot x + read^2) scaled by `factor`.
WaterParams with_sensor_noise(WaterParams w, double factor) {
  w.noise_shot *= factor * factor;
  w.noise_read *= factor;
  return w;
}

}  // namespace

void simulate_sequence(const SimulateOptions& o, const Progress& progress) {
  if (o.out_dir.empty()) throw std::invalid_argument("simulate: no output folder given");
  if (!(o.sensor_noise >= 0 && o.sensor_noise <= 4))
    throw std::invalid_argument("simulate: --sensor-noise must be in [0, 4]");
  const bool dynamic = o.condition == "dynamic";
  const Condition fixed = dynamic ? Condition{} : preset(o.condition);  // validates the name
  const camera::PinholeCamera cam = make_camera(o);
  const std::vector<TimedPose> poses = make_trajectory(o.trajectory, o.scene, o.seed);

  const fs::path out(o.out_dir);
  prepare_dir(out / "rgb");
  if (o.write_depth) prepare_dir(out / "depth");
  const Scene scene(o.scene, derive_seed(o.seed, 100));
  const Renderer renderer(scene, cam);
  camera::save_camera_yaml(cam, (out / "camera.yaml").string());

  std::ofstream rgb_txt = open_out(out / "rgb.txt");
  std::ofstream gt_txt = open_out(out / "groundtruth.txt");
  std::ofstream labels_txt = open_out(out / "labels.txt");
  std::ofstream cond_txt = open_out(out / "conditions.txt");
  std::unique_ptr<std::ofstream> depth_txt;
  if (o.write_depth) depth_txt = std::make_unique<std::ofstream>(open_out(out / "depth.txt"));
  rgb_txt << "# simulated sequence: condition " << o.condition << ", trajectory " << o.trajectory.shape
          << ", seed " << o.seed << "\n# timestamp filename\n";
  gt_txt << "# ground truth camera-to-world, world z up, pool floor base z = 0\n"
         << "# timestamp tx ty tz qx qy qz qw\n";
  labels_txt << "# timestamp filename class\n";
  cond_txt << "# timestamp darkness turbidity greenness\n";
  if (depth_txt) *depth_txt << "# timestamp filename (16-bit PNG, z-depth in 0.1 mm; 0 = none)\n";

  RenderOutput frame;
  const int n = static_cast<int>(poses.size());
  for (int i = 0; i < n; ++i) {
    const TimedPose& pose = poses[i];
    const Condition cond = dynamic ? dynamic_condition(n > 1 ? static_cast<double>(i) / (n - 1) : 0.0) : fixed;
    renderer.render(pose.T_wc, with_sensor_noise(cond.to_params(), o.sensor_noise),
                    derive_seed(o.seed, 1000000 + static_cast<std::uint64_t>(i)), frame);
    char name[32];
    std::snprintf(name, sizeof(name), "%06d.png", i);
    write_png(out / "rgb" / name, frame.image, o.png_compression);
    std::ostringstream ts;
    ts << std::fixed << std::setprecision(6) << pose.timestamp;
    rgb_txt << ts.str() << " rgb/" << name << "\n";
    labels_txt << ts.str() << " rgb/" << name << " " << class_name(cond.label()) << "\n";
    cond_txt << ts.str() << " " << cond.darkness << " " << cond.turbidity << " " << cond.greenness << "\n";
    const Eigen::Quaterniond q(pose.T_wc.linear());
    const Eigen::Vector3d t = pose.T_wc.translation();
    gt_txt << ts.str() << " " << t.x() << " " << t.y() << " " << t.z() << " " << q.x() << " " << q.y() << " "
           << q.z() << " " << q.w() << "\n";
    if (o.write_depth) {
      // Range along the ray -> depth along the optical axis (z of the camera frame).
      cv::Mat depth(cam.height, cam.width, CV_16U);
      for (int v = 0; v < cam.height; ++v)
        for (int u = 0; u < cam.width; ++u) {
          const float r = frame.range.at<float>(v, u);
          const Eigen::Vector3d ray = cam.unproject({u, v});
          const double z = std::isfinite(r) ? r / ray.norm() : 0.0;
          depth.at<uint16_t>(v, u) = static_cast<uint16_t>(std::clamp(z * 1e4, 0.0, 65535.0));
        }
      write_png(out / "depth" / name, depth, o.png_compression);
      *depth_txt << ts.str() << " depth/" << name << "\n";
    }
    if (progress) progress(i + 1, n);
  }
  if (!rgb_txt || !gt_txt || !labels_txt || !cond_txt)
    throw std::runtime_error("simulate: writing the index files in " + out.string() + " failed");

  std::ofstream meta = open_out(out / "meta.json");
  meta << "{\n";
  write_common_json(meta, o, cam);
  const TrajectoryOptions& tr = o.trajectory;
  meta << "  \"condition\": " << aie::host::json_escape(o.condition) << ",\n";
  meta << "  \"sensor_noise\": " << o.sensor_noise << ",\n";
  if (!dynamic) {
    meta << "  \"condition_strengths\": {\"darkness\": " << fixed.darkness << ", \"turbidity\": "
         << fixed.turbidity << ", \"greenness\": " << fixed.greenness << "},\n  \"water\": ";
    write_water_json(meta, with_sensor_noise(fixed.to_params(), o.sensor_noise));
    meta << ",\n";
  }
  meta << "  \"trajectory\": {\"shape\": \"" << tr.shape << "\", \"frames\": " << tr.frames << ", \"fps\": "
       << tr.fps << ", \"speed\": " << tr.speed << ", \"altitude\": " << tr.altitude << ", \"tilt_deg\": "
       << tr.tilt_deg << ", \"start_time\": " << tr.start_time << "},\n"
       << "  \"label_thresholds\": {\"darkness\": " << kLowlightThreshold << ", \"turbidity\": "
       << kTurbidThreshold << "},\n"
       << "  \"depth\": " << (o.write_depth ? "true" : "false") << "\n}\n";
}

constexpr double kDarkTurbidMin = 0.4;

void simulate_classifier_set(const SimulateOptions& o, int per_class, const Progress& progress) {
  if (o.out_dir.empty()) throw std::invalid_argument("simulate: no output folder given");
  if (per_class < 1) throw std::invalid_argument("simulate: --classifier-set needs N >= 1");
  if (o.camera_path && !o.wide_variation)
    throw std::invalid_argument("simulate: --camera-path widens --wide-variation; give both");
  const camera::PinholeCamera cam = make_camera(o);
  const fs::path out(o.out_dir);
  const ConditionClass classes[] = {ConditionClass::normal, ConditionClass::lowlight, ConditionClass::turbid,
                                    ConditionClass::lowlight_turbid};
  for (ConditionClass c : classes) prepare_dir(out / class_name(c));
  std::ofstream index = open_out(out / "index.csv");
  index << "path,class,darkness,turbidity,greenness,x,y,z,heading_deg,tilt_deg,scene\n";

  // A new random scene every `images_per_scene` images, so the set covers many seabeds.
  const int images_per_scene = 64;
  const int total = 4 * per_class;
  Rng rng(derive_seed(o.seed, 500));
  std::unique_ptr<Scene> scene;
  std::unique_ptr<Renderer> renderer;
  int scene_index = -1;
  RenderOutput frame;
  for (int i = 0; i < total; ++i) {
    if (i / images_per_scene != scene_index) {
      scene_index = i / images_per_scene;
      renderer.reset();
      scene = std::make_unique<Scene>(o.scene, derive_seed(o.seed, 200 + static_cast<std::uint64_t>(scene_index)));
      renderer = std::make_unique<Renderer>(*scene, cam);
    }
    // Interleave classes so every scene shows all four.
    const ConditionClass cls = classes[i % 4];
    Condition cond;
    const bool dark = cls == ConditionClass::lowlight || cls == ConditionClass::lowlight_turbid;
    const bool turbid = cls == ConditionClass::turbid || cls == ConditionClass::lowlight_turbid;
    // Strengths kept clear of the label thresholds so every label is unambiguous.
    // In the dark the veil is only the lamp's own backscatter, so a weak
    // turbidity that is plain in daylight (0.27) hides in the scene and pose
    // variation of a dark frame: dark turbid frames start at 0.4.
    cond.darkness = dark ? rng.uniform(0.38, 0.92) : rng.uniform(0.0, 0.12);
    cond.turbidity = turbid ? rng.uniform(dark ? kDarkTurbidMin : 0.27, 0.9) : rng.uniform(0.0, o.wide_variation ? 0.12 : 0.08);
    cond.greenness = rng.uniform(0.0, 1.0);
    if (cond.label() != cls) throw std::logic_error("classifier set: strength ranges disagree with labels");
    const SceneOptions& pool = o.scene;
    const double x = rng.uniform(0.5, pool.length - 0.5), y = rng.uniform(0.45, pool.width - 0.45);
    const double z = rng.uniform(0.5, 1.2);
    const double heading = rng.uniform(-kPi, kPi), tilt = rng.uniform(5.0, 50.0);
    Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
    T.linear() = camera_orientation(heading, tilt * kPi / 180.0, rng.uniform(-0.08, 0.08), rng.uniform(-0.08, 0.08));
    T.translation() = Eigen::Vector3d(x, y, z);
    // Varied captures so that a classifier trained here carries over to other
    // cameras and water (docs/design/0004-classifier-training-data.md).
    if (o.wide_variation) {
      auto variation = draw_capture_variation(derive_seed(o.seed, 4000000 + static_cast<std::uint64_t>(i)));
      if (o.camera_path)
        draw_camera_path(derive_seed(o.seed, 5000000 + static_cast<std::uint64_t>(i)), variation, o.flat_pedestal);
      renderer->render(T, vary_water(cond, variation), derive_seed(o.seed, 3000000 + static_cast<std::uint64_t>(i)),
                       frame);
      apply_capture(frame.image, variation);
    } else {
      renderer->render(T, cond.to_params(), derive_seed(o.seed, 3000000 + static_cast<std::uint64_t>(i)), frame);
    }
    char name[48];
    std::snprintf(name, sizeof(name), "%s/%06d.png", class_name(cls), i / 4);
    write_png(out / name, frame.image, o.png_compression);
    index << name << "," << class_name(cls) << "," << cond.darkness << "," << cond.turbidity << ","
          << cond.greenness << "," << x << "," << y << "," << z << "," << heading * 180 / kPi << "," << tilt
          << "," << scene_index << "\n";
    if (progress) progress(i + 1, total);
  }
  if (!index) throw std::runtime_error("simulate: writing " + (out / "index.csv").string() + " failed");
  std::ofstream meta = open_out(out / "meta.json");
  meta << "{\n";
  write_common_json(meta, o, cam);
  meta << "  \"classifier_set\": {\"per_class\": " << per_class << ", \"images_per_scene\": " << images_per_scene
       << ", \"classes\": [\"normal\", \"lowlight\", \"turbid\", \"lowlight_turbid\"],"
       << " \"darkness_ranges\": {\"dark\": [0.38, 0.92], \"light\": [0.0, 0.12]},"
       << " \"turbidity_ranges\": {\"turbid\": [0.27, 0.9], \"turbid_when_dark\": [" << kDarkTurbidMin
       << ", 0.9], \"clear\": [0.0, " << (o.wide_variation ? 0.12 : 0.08) << "]}, \"wide_variation\": "
       << (o.wide_variation ? "true" : "false") << ", \"camera_path\": " << (o.camera_path ? "true" : "false")
       << ", \"flat_pedestal\": " << (o.camera_path && o.flat_pedestal ? "true" : "false") << "},\n"
       << "  \"label_thresholds\": {\"darkness\": " << kLowlightThreshold << ", \"turbidity\": "
       << kTurbidThreshold << "}\n}\n";
}

void simulate_photo_set(const SimulateOptions& o, const std::vector<std::string>& photos, int per_photo,
                        double holdout, const Progress& progress) {
  if (o.out_dir.empty()) throw std::invalid_argument("simulate: no output folder given");
  if (per_photo < 1) throw std::invalid_argument("simulate: --per-photo needs N >= 1");
  if (!(holdout >= 0 && holdout < 1)) throw std::invalid_argument("simulate: --holdout must be in [0, 1)");
  if (photos.empty()) throw std::invalid_argument("simulate: no photographs given");
  const fs::path out(o.out_dir);
  const ConditionClass classes[] = {ConditionClass::normal, ConditionClass::lowlight, ConditionClass::turbid,
                                    ConditionClass::lowlight_turbid};
  for (const char* split : {"train", "val"})
    for (ConditionClass c : classes) prepare_dir(out / split / class_name(c));
  // The split is by photograph, decided before any frame is drawn.
  std::vector<size_t> order(photos.size());
  for (size_t i = 0; i < order.size(); ++i) order[i] = i;
  Rng shuffle(derive_seed(o.seed, 600));
  for (size_t i = order.size(); i > 1; --i) std::swap(order[i - 1], order[shuffle.next() % i]);
  const size_t n_val = static_cast<size_t>(std::lround(holdout * static_cast<double>(photos.size())));
  std::vector<bool> is_val(photos.size(), false);
  for (size_t k = 0; k < n_val; ++k) is_val[order[k]] = true;

  std::ofstream index = open_out(out / "index.csv");
  index << "path,split,class,photo,darkness,turbidity,greenness,near_m,far_m\n";
  const int total = static_cast<int>(photos.size()) * 4 * per_photo;
  int done = 0;
  for (size_t p = 0; p < photos.size(); ++p) {
    const cv::Mat photo = cv::imread(photos[p], cv::IMREAD_COLOR);
    if (photo.empty()) throw std::runtime_error("simulate: " + photos[p] + " cannot be read as an image");
    Rng rng(derive_seed(o.seed, 700 + p));
    for (int k = 0; k < 4 * per_photo; ++k) {
      const ConditionClass cls = classes[k % 4];
      const bool dark = cls == ConditionClass::lowlight || cls == ConditionClass::lowlight_turbid;
      const bool turbid = cls == ConditionClass::turbid || cls == ConditionClass::lowlight_turbid;
      Condition cond;  // the classifier set's ranges (simulate_classifier_set)
      cond.darkness = dark ? rng.uniform(0.38, 0.92) : rng.uniform(0.0, 0.12);
      cond.turbidity = turbid ? rng.uniform(dark ? kDarkTurbidMin : 0.27, 0.9) : rng.uniform(0.0, 0.12);
      cond.greenness = rng.uniform(0.0, 1.0);
      if (cond.label() != cls) throw std::logic_error("photo set: strength ranges disagree with labels");
      const double near_m = rng.uniform(0.5, 1.5), far_m = near_m + rng.uniform(0.2, 2.5);
      const std::uint64_t variation_seed = rng.next();
      auto variation = draw_capture_variation(variation_seed);
      if (o.camera_path) draw_camera_path(derive_seed(variation_seed, 1), variation, o.flat_pedestal);
      const cv::Mat img = photo_in_water(photo, cond, variation, near_m, far_m, rng.next());
      char name[64];
      std::snprintf(name, sizeof(name), "%s/%s/p%04zu_%02d.png", is_val[p] ? "val" : "train", class_name(cls), p,
                    k / 4);
      write_png(out / name, img, o.png_compression);
      index << name << "," << (is_val[p] ? "val" : "train") << "," << class_name(cls) << "," << photos[p] << ","
            << cond.darkness << "," << cond.turbidity << "," << cond.greenness << "," << near_m << "," << far_m
            << "\n";
      if (progress) progress(++done, total);
    }
  }
  if (!index) throw std::runtime_error("simulate: writing " + (out / "index.csv").string() + " failed");
}

}  // namespace aie::sim
