// Result plots drawn with OpenCV: top and side views of the ground truth and
// the aligned estimate, and the ATE over time.
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <stdexcept>

#include "aie/eval/evaluate.hpp"

namespace aie::eval {

namespace {

const cv::Scalar kBlack(0, 0, 0), kGrey(200, 200, 200), kGt(60, 60, 60), kEst(30, 90, 230), kErr(180, 80, 20);
const int kFont = cv::FONT_HERSHEY_SIMPLEX;

// A "nice" tick spacing (1, 2 or 5 x 10^k) giving about `target` ticks.
double tick_step(double range, int target) {
  const double raw = range / std::max(1, target);
  const double mag = std::pow(10.0, std::floor(std::log10(raw)));
  for (double m : {1.0, 2.0, 5.0, 10.0})
    if (m * mag >= raw) return m * mag;
  return 10 * mag;
}

std::string format_tick(double v, double step) {
  char buf[32];
  const int decimals = std::max(0, static_cast<int>(-std::floor(std::log10(step) + 1e-9)));
  std::snprintf(buf, sizeof(buf), "%.*f", decimals, std::abs(v) < step * 1e-6 ? 0.0 : v);
  return buf;
}

struct Axes {
  cv::Rect area;  // plotting area in pixels
  double x0, x1, y0, y1;
  cv::Point map(double x, double y) const {
    return {area.x + static_cast<int>(std::lround((x - x0) / (x1 - x0) * area.width)),
            area.y + area.height - static_cast<int>(std::lround((y - y0) / (y1 - y0) * area.height))};
  }
};

// Data ranges with a margin; with `equal`, the same metres per pixel on both axes.
Axes make_axes(const cv::Rect& area, double x0, double x1, double y0, double y1, bool equal) {
  if (x1 - x0 < 1e-9) { x0 -= 0.5; x1 += 0.5; }
  if (y1 - y0 < 1e-9) { y0 -= 0.5; y1 += 0.5; }
  const double mx = 0.05 * (x1 - x0), my = 0.05 * (y1 - y0);
  x0 -= mx; x1 += mx; y0 -= my; y1 += my;
  if (equal) {
    const double sx = (x1 - x0) / area.width, sy = (y1 - y0) / area.height;
    if (sx > sy) {
      const double c = 0.5 * (y0 + y1), h = sx * area.height * 0.5;
      y0 = c - h; y1 = c + h;
    } else {
      const double c = 0.5 * (x0 + x1), w = sy * area.width * 0.5;
      x0 = c - w; x1 = c + w;
    }
  }
  return {area, x0, x1, y0, y1};
}

void draw_frame(cv::Mat& img, const Axes& a, const std::string& title, const std::string& xlabel,
                const std::string& ylabel) {
  const double sx = tick_step(a.x1 - a.x0, 6), sy = tick_step(a.y1 - a.y0, 5);
  for (double x = std::ceil(a.x0 / sx) * sx; x <= a.x1; x += sx) {
    const cv::Point p = a.map(x, a.y0);
    cv::line(img, {p.x, a.area.y}, {p.x, a.area.y + a.area.height}, kGrey, 1);
    const std::string s = format_tick(x, sx);
    int base;
    const cv::Size ts = cv::getTextSize(s, kFont, 0.45, 1, &base);
    cv::putText(img, s, {p.x - ts.width / 2, a.area.y + a.area.height + 18}, kFont, 0.45, kBlack, 1, cv::LINE_AA);
  }
  for (double y = std::ceil(a.y0 / sy) * sy; y <= a.y1; y += sy) {
    const cv::Point p = a.map(a.x0, y);
    cv::line(img, {a.area.x, p.y}, {a.area.x + a.area.width, p.y}, kGrey, 1);
    const std::string s = format_tick(y, sy);
    int base;
    const cv::Size ts = cv::getTextSize(s, kFont, 0.45, 1, &base);
    cv::putText(img, s, {a.area.x - ts.width - 6, p.y + 5}, kFont, 0.45, kBlack, 1, cv::LINE_AA);
  }
  cv::rectangle(img, a.area, kBlack, 1);
  int base;
  const cv::Size tt = cv::getTextSize(title, kFont, 0.6, 1, &base);
  cv::putText(img, title, {a.area.x + (a.area.width - tt.width) / 2, a.area.y - 10}, kFont, 0.6, kBlack, 1,
              cv::LINE_AA);
  const cv::Size xl = cv::getTextSize(xlabel, kFont, 0.5, 1, &base);
  cv::putText(img, xlabel, {a.area.x + (a.area.width - xl.width) / 2, a.area.y + a.area.height + 40}, kFont, 0.5,
              kBlack, 1, cv::LINE_AA);
  // Vertical y label: draw on a strip, rotate.
  const cv::Size yl = cv::getTextSize(ylabel, kFont, 0.5, 1, &base);
  cv::Mat strip(yl.height + 8, yl.width + 4, CV_8UC3, cv::Scalar(255, 255, 255));
  cv::putText(strip, ylabel, {2, yl.height + 2}, kFont, 0.5, kBlack, 1, cv::LINE_AA);
  cv::rotate(strip, strip, cv::ROTATE_90_COUNTERCLOCKWISE);
  const int x = std::max(0, a.area.x - 62);
  const int y = std::max(0, a.area.y + (a.area.height - strip.rows) / 2);
  if (y + strip.rows <= img.rows && x + strip.cols <= img.cols) strip.copyTo(img(cv::Rect(x, y, strip.cols, strip.rows)));
}

void draw_path(cv::Mat& img, const Axes& a, const std::vector<cv::Point2d>& pts, const cv::Scalar& colour, int width) {
  std::vector<cv::Point> px;
  px.reserve(pts.size());
  for (const auto& p : pts) px.push_back(a.map(p.x, p.y));
  cv::Mat roi = img(a.area);
  (void)roi;
  cv::polylines(img, px, false, colour, width, cv::LINE_AA);
}

void draw_view(cv::Mat& img, const cv::Rect& area, const std::vector<Eigen::Vector3d>& gt_all,
               const EvalResult& r, int ax, int ay, const std::string& title) {
  const char* names[] = {"x [m]", "y [m]", "z [m]"};
  double x0 = 1e300, x1 = -1e300, y0 = 1e300, y1 = -1e300;
  for (const auto* set : {&gt_all, &r.est_positions})
    for (const auto& p : *set) {
      x0 = std::min(x0, p[ax]); x1 = std::max(x1, p[ax]);
      y0 = std::min(y0, p[ay]); y1 = std::max(y1, p[ay]);
    }
  const Axes a = make_axes(area, x0, x1, y0, y1, true);
  draw_frame(img, a, title, names[ax], names[ay]);
  std::vector<cv::Point2d> g, e;
  for (const auto& p : gt_all) g.emplace_back(p[ax], p[ay]);
  for (const auto& p : r.est_positions) e.emplace_back(p[ax], p[ay]);
  cv::Mat clip = img.clone();
  draw_path(clip, a, g, kGt, 2);
  draw_path(clip, a, e, kEst, 2);
  clip(area).copyTo(img(area));  // keep lines inside the frame
  cv::rectangle(img, area, kBlack, 1);
}

}  // namespace

void plot_result(const EvalResult& r, const Trajectory& gt, const std::string& path, const std::string& title) {
  const int W = 1400, H = 1050;
  cv::Mat img(H, W, CV_8UC3, cv::Scalar(255, 255, 255));
  std::vector<Eigen::Vector3d> gt_all;
  for (const auto& p : gt.poses) gt_all.push_back(p.t);
  // Top view: the two axes along which the ground truth spreads most; side
  // view: the first of them against the remaining one.
  Eigen::Vector3d lo = Eigen::Vector3d::Constant(1e300), hi = -lo;
  for (const auto& p : gt_all) { lo = lo.cwiseMin(p); hi = hi.cwiseMax(p); }
  const Eigen::Vector3d extent = hi - lo;
  int order[3] = {0, 1, 2};
  std::sort(order, order + 3, [&](int a, int b) { return extent[a] > extent[b]; });
  const int a0 = std::min(order[0], order[1]), a1 = std::max(order[0], order[1]);
  draw_view(img, cv::Rect(90, 70, 560, 480), gt_all, r, a0, a1, "top view");
  draw_view(img, cv::Rect(800, 70, 560, 480), gt_all, r, order[0], order[2], "side view");

  // Legend.
  cv::line(img, {90, 30}, {130, 30}, kGt, 2, cv::LINE_AA);
  cv::putText(img, "ground truth", {138, 35}, kFont, 0.5, kBlack, 1, cv::LINE_AA);
  cv::line(img, {270, 30}, {310, 30}, kEst, 2, cv::LINE_AA);
  char legend[160];
  std::snprintf(legend, sizeof(legend), "estimate (%s aligned, scale %.4g)", alignment_name(r.options.align), r.scale);
  cv::putText(img, legend, {318, 35}, kFont, 0.5, kBlack, 1, cv::LINE_AA);
  if (!title.empty()) cv::putText(img, title, {800, 35}, kFont, 0.55, kBlack, 1, cv::LINE_AA);

  // Error over time.
  const cv::Rect err_area(90, 650, 1270, 320);
  const double t0 = r.times.empty() ? 0 : r.times.front();
  double tmax = 0, emax = 0;
  for (size_t k = 0; k < r.times.size(); ++k) {
    tmax = std::max(tmax, r.times[k] - t0);
    emax = std::max(emax, r.ate_errors[k]);
  }
  Axes a = make_axes(err_area, 0, std::max(tmax, 1e-3), 0, std::max(emax, 1e-6), false);
  a.y0 = 0;
  char etitle[200];
  std::snprintf(etitle, sizeof(etitle), "ATE over time: rms %.4g m, mean %.4g m, median %.4g m, max %.4g m (%zu poses, coverage %.1f%%)",
                r.ate.rms, r.ate.mean, r.ate.median, r.ate.max, r.matched, 100 * r.coverage);
  draw_frame(img, a, etitle, "time since first matched pose [s]", "ATE [m]");
  std::vector<cv::Point> px;
  for (size_t k = 0; k < r.times.size(); ++k) px.push_back(a.map(r.times[k] - t0, r.ate_errors[k]));
  cv::polylines(img, px, false, kErr, 2, cv::LINE_AA);
  const cv::Point rms_a = a.map(0, r.ate.rms), rms_b = a.map(a.x1, r.ate.rms);
  cv::line(img, rms_a, rms_b, kEst, 1, cv::LINE_AA);
  cv::putText(img, "rms", {rms_b.x - 30, rms_b.y - 5}, kFont, 0.45, kEst, 1, cv::LINE_AA);
  if (!cv::imwrite(path, img)) throw std::runtime_error("plot " + path + ": cannot be written");
}

}  // namespace aie::eval
