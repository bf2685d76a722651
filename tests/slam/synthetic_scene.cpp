#include "synthetic_scene.hpp"

#include <Eigen/SVD>
#include <cmath>
#include <limits>
#include <opencv2/imgproc.hpp>
#include <random>

namespace aie::slam::test {

namespace {

constexpr double kTexelsPerMetre = 160.0;

cv::Mat make_texture(double u_size, double v_size, std::mt19937& rng) {
  const int w = static_cast<int>(u_size * kTexelsPerMetre), h = static_cast<int>(v_size * kTexelsPerMetre);
  cv::Mat tex(h, w, CV_8U, cv::Scalar(128));
  std::uniform_real_distribution<double> ux(0, w), uy(0, h), size(4, 40), gray(20, 235);
  // Random rectangles and discs: sharp corners at many scales for FAST.
  const int shapes = w * h / 180;
  for (int i = 0; i < shapes; ++i) {
    const cv::Point c(static_cast<int>(ux(rng)), static_cast<int>(uy(rng)));
    const int s = static_cast<int>(size(rng));
    const cv::Scalar g(gray(rng));
    if (i % 3 == 0)
      cv::circle(tex, c, s / 2, g, cv::FILLED, cv::LINE_AA);
    else
      cv::rectangle(tex, cv::Rect(c.x, c.y, s, static_cast<int>(size(rng))), g, cv::FILLED);
  }
  cv::GaussianBlur(tex, tex, cv::Size(3, 3), 0.8);
  return tex;
}

}  // namespace

SyntheticRoom::SyntheticRoom(double sx, double sy, double sz, unsigned seed) {
  std::mt19937 rng(seed);
  const double hx = sx / 2, hy = sy / 2;
  auto add = [&](Eigen::Vector3d o, Eigen::Vector3d u, Eigen::Vector3d v, double us, double vs) {
    planes_.push_back({o, u, v, us, vs, make_texture(us, vs, rng)});
  };
  add({-hx, -hy, 0}, Eigen::Vector3d::UnitX(), Eigen::Vector3d::UnitY(), sx, sy);   // floor
  add({-hx, -hy, sz}, Eigen::Vector3d::UnitX(), Eigen::Vector3d::UnitY(), sx, sy);  // ceiling
  add({-hx, -hy, 0}, Eigen::Vector3d::UnitX(), Eigen::Vector3d::UnitZ(), sx, sz);   // y = -hy
  add({-hx, hy, 0}, Eigen::Vector3d::UnitX(), Eigen::Vector3d::UnitZ(), sx, sz);    // y = +hy
  add({-hx, -hy, 0}, Eigen::Vector3d::UnitY(), Eigen::Vector3d::UnitZ(), sy, sz);   // x = -hx
  add({hx, -hy, 0}, Eigen::Vector3d::UnitY(), Eigen::Vector3d::UnitZ(), sy, sz);    // x = +hx
  // Two pillars give depth discontinuities.
  for (double px : {-1.8, 1.6}) {
    const double py = px < 0 ? 1.7 : -1.9, w = 0.5;
    add({px - w / 2, py - w / 2, 0}, Eigen::Vector3d::UnitX(), Eigen::Vector3d::UnitZ(), w, sz);
    add({px - w / 2, py + w / 2, 0}, Eigen::Vector3d::UnitX(), Eigen::Vector3d::UnitZ(), w, sz);
    add({px - w / 2, py - w / 2, 0}, Eigen::Vector3d::UnitY(), Eigen::Vector3d::UnitZ(), w, sz);
    add({px + w / 2, py - w / 2, 0}, Eigen::Vector3d::UnitY(), Eigen::Vector3d::UnitZ(), w, sz);
  }
}

SyntheticRoom SyntheticRoom::repetitive_corridor(double length, double period, unsigned seed) {
  std::mt19937 rng(seed);
  SyntheticRoom room;
  const int tiles = static_cast<int>(std::ceil(length / period));
  auto add = [&](Eigen::Vector3d o, Eigen::Vector3d v, double v_size) {
    cv::Mat tiled;
    cv::repeat(make_texture(period, v_size, rng), 1, tiles, tiled);
    room.planes_.push_back({o, Eigen::Vector3d::UnitX(), v, tiles * period, v_size, tiled});
  };
  add({0, 1.5, 0}, Eigen::Vector3d::UnitZ(), 2.5);    // the wall
  add({0, -0.5, 0}, Eigen::Vector3d::UnitY(), 2.0);  // the floor
  return room;
}

cv::Mat SyntheticRoom::render(const aie::camera::PinholeCamera& cam, const Eigen::Isometry3d& T_wc) const {
  cv::Mat image(cam.height, cam.width, CV_8U, cv::Scalar(0));
  const Eigen::Matrix3d R = T_wc.rotation();
  const Eigen::Vector3d C = T_wc.translation();
  struct Prepared {
    Eigen::Vector3d n;
    double d;
  };
  std::vector<Prepared> prep;
  for (const auto& p : planes_) {
    const Eigen::Vector3d n = p.u_axis.cross(p.v_axis);
    prep.push_back({n, n.dot(p.origin)});
  }
  for (int y = 0; y < cam.height; ++y) {
    uchar* row = image.ptr<uchar>(y);
    for (int x = 0; x < cam.width; ++x) {
      const Eigen::Vector3d ray_c = cam.unproject(Eigen::Vector2d(x, y));
      const Eigen::Vector3d ray = R * ray_c;
      double best_t = std::numeric_limits<double>::max();
      int best = -1;
      double bu = 0, bv = 0;
      for (size_t i = 0; i < planes_.size(); ++i) {
        const double denom = prep[i].n.dot(ray);
        if (std::abs(denom) < 1e-12) continue;
        const double t = (prep[i].d - prep[i].n.dot(C)) / denom;
        if (t <= 1e-6 || t >= best_t) continue;
        const Eigen::Vector3d hit = C + t * ray - planes_[i].origin;
        const double u = hit.dot(planes_[i].u_axis), v = hit.dot(planes_[i].v_axis);
        if (u < 0 || v < 0 || u > planes_[i].u_size || v > planes_[i].v_size) continue;
        best_t = t;
        best = static_cast<int>(i);
        bu = u;
        bv = v;
      }
      if (best < 0) continue;
      const cv::Mat& tex = planes_[best].texture;
      const double tx = std::min(bu * kTexelsPerMetre, tex.cols - 1.001), ty = std::min(bv * kTexelsPerMetre, tex.rows - 1.001);
      const int ix = static_cast<int>(tx), iy = static_cast<int>(ty);
      const double fx = tx - ix, fy = ty - iy;
      const int ix1 = std::min(ix + 1, tex.cols - 1), iy1 = std::min(iy + 1, tex.rows - 1);
      const double v = (1 - fx) * (1 - fy) * tex.at<uchar>(iy, ix) + fx * (1 - fy) * tex.at<uchar>(iy, ix1) +
                       (1 - fx) * fy * tex.at<uchar>(iy1, ix) + fx * fy * tex.at<uchar>(iy1, ix1);
      row[x] = static_cast<uchar>(std::lround(v));
    }
  }
  return image;
}

aie::camera::PinholeCamera test_camera() {
  aie::camera::PinholeCamera cam;
  cam.width = 640;
  cam.height = 480;
  cam.fx = cam.fy = 450;
  cam.cx = 319.5;
  cam.cy = 239.5;
  cam.fps = 20;
  return cam;
}

std::vector<StampedPose> corridor_walk(int frames, double fps, double speed) {
  const Eigen::Vector3d forward = Eigen::Vector3d(0, std::cos(0.5), -std::sin(0.5)).normalized();
  const Eigen::Vector3d right = forward.cross(Eigen::Vector3d::UnitZ()).normalized();
  std::vector<StampedPose> out;
  for (int i = 0; i < frames; ++i) {
    const double t = i / fps;
    Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
    T.linear().col(0) = right;
    T.linear().col(1) = forward.cross(right);
    T.linear().col(2) = forward;
    T.translation() = Eigen::Vector3d(0.6 + speed * t, 0, 1.0);
    out.push_back({t, T, 0});
  }
  return out;
}

std::vector<StampedPose> circle_trajectory(int frames, double fps, double radius, double period_s) {
  std::vector<StampedPose> out;
  for (int i = 0; i < frames; ++i) {
    const double t = i / fps;
    const double a = 2 * M_PI * t / period_s;
    const Eigen::Vector3d position(radius * std::cos(a), radius * std::sin(a), 1.5 + 0.1 * std::sin(2 * a));
    // Look outwards, turned 40 degrees towards the motion, slightly down.
    const double yaw = a + 40.0 * M_PI / 180.0;
    const Eigen::Vector3d forward(std::cos(yaw), std::sin(yaw), -0.15);
    const Eigen::Vector3d z = forward.normalized();
    const Eigen::Vector3d x = z.cross(Eigen::Vector3d::UnitZ()).normalized();  // right
    const Eigen::Vector3d y = z.cross(x);                                     // down
    Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
    T.linear().col(0) = x;
    T.linear().col(1) = y;
    T.linear().col(2) = z;
    T.translation() = position;
    out.push_back({t, T, 0});
  }
  return out;
}

double ate_rms_sim3(const std::vector<StampedPose>& estimate, const std::vector<StampedPose>& truth, int* matched) {
  std::vector<Eigen::Vector3d> est, gt;
  size_t j = 0;
  for (const auto& e : estimate) {
    while (j < truth.size() && truth[j].timestamp < e.timestamp - 1e-3) ++j;
    if (j < truth.size() && std::abs(truth[j].timestamp - e.timestamp) <= 1e-3) {
      est.push_back(e.T_world_cam.translation());
      gt.push_back(truth[j].T_world_cam.translation());
    }
  }
  if (matched) *matched = static_cast<int>(est.size());
  if (est.size() < 3) return std::numeric_limits<double>::infinity();
  const size_t n = est.size();
  Eigen::Vector3d me = Eigen::Vector3d::Zero(), mg = Eigen::Vector3d::Zero();
  for (size_t i = 0; i < n; ++i) {
    me += est[i];
    mg += gt[i];
  }
  me /= n;
  mg /= n;
  Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
  double var_e = 0;
  for (size_t i = 0; i < n; ++i) {
    cov += (gt[i] - mg) * (est[i] - me).transpose();
    var_e += (est[i] - me).squaredNorm();
  }
  cov /= n;
  var_e /= n;
  Eigen::JacobiSVD<Eigen::Matrix3d> svd(cov, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Eigen::Matrix3d S = Eigen::Matrix3d::Identity();
  if (svd.matrixU().determinant() * svd.matrixV().determinant() < 0) S(2, 2) = -1;
  const Eigen::Matrix3d R = svd.matrixU() * S * svd.matrixV().transpose();
  const double s = (svd.singularValues().asDiagonal() * S).trace() / var_e;
  const Eigen::Vector3d t = mg - s * R * me;
  double sum = 0;
  for (size_t i = 0; i < n; ++i) sum += (s * R * est[i] + t - gt[i]).squaredNorm();
  return std::sqrt(sum / n);
}

}  // namespace aie::slam::test
