#include "aie/slam/feature/orb_extractor.hpp"

#include <algorithm>
#include <cmath>
#include <list>
#include <opencv2/features2d.hpp>
#include <opencv2/imgproc.hpp>
#include <random>
#include <stdexcept>
#include <string>

namespace aie::slam {

namespace {

struct QuadNode {
  int x0, x1, y0, y1;  // [x0, x1) x [y0, y1)
  std::vector<int> members;
};

}  // namespace

std::vector<cv::KeyPoint> quadtree_distribute(const std::vector<cv::KeyPoint>& candidates, int min_x, int max_x,
                                              int min_y, int max_y, int wanted) {
  if (candidates.empty() || wanted <= 0) return {};
  // Start with roughly square root nodes so a wide image splits evenly.
  const int w = max_x - min_x, h = max_y - min_y;
  const int roots = std::max(1, static_cast<int>(std::lround(static_cast<double>(w) / std::max(1, h))));
  std::list<QuadNode> nodes;
  for (int r = 0; r < roots; ++r) nodes.push_back({min_x + w * r / roots, min_x + w * (r + 1) / roots, min_y, max_y, {}});
  for (size_t i = 0; i < candidates.size(); ++i) {
    const int r = std::clamp(static_cast<int>((candidates[i].pt.x - min_x) * roots / std::max(1, w)), 0, roots - 1);
    auto it = nodes.begin();
    std::advance(it, r);
    it->members.push_back(static_cast<int>(i));
  }
  nodes.remove_if([](const QuadNode& n) { return n.members.empty(); });

  auto split = [&](const QuadNode& n, std::vector<QuadNode>& out) {
    const int mx = (n.x0 + n.x1) / 2, my = (n.y0 + n.y1) / 2;
    QuadNode c[4] = {{n.x0, mx, n.y0, my, {}}, {mx, n.x1, n.y0, my, {}}, {n.x0, mx, my, n.y1, {}}, {mx, n.x1, my, n.y1, {}}};
    for (int i : n.members) {
      const cv::Point2f& p = candidates[i].pt;
      const int q = (p.x >= mx ? 1 : 0) + (p.y >= my ? 2 : 0);
      c[q].members.push_back(i);
    }
    for (auto& q : c)
      if (!q.members.empty()) out.push_back(std::move(q));
  };

  // Split the most populated nodes first until there are enough leaves.
  while (static_cast<int>(nodes.size()) < wanted) {
    std::vector<std::list<QuadNode>::iterator> splittable;
    for (auto it = nodes.begin(); it != nodes.end(); ++it)
      if (it->members.size() > 1 && it->x1 - it->x0 > 1 && it->y1 - it->y0 > 1) splittable.push_back(it);
    if (splittable.empty()) break;
    std::stable_sort(splittable.begin(), splittable.end(),
                     [](const auto& a, const auto& b) { return a->members.size() > b->members.size(); });
    bool grew = false;
    for (auto it : splittable) {
      if (static_cast<int>(nodes.size()) >= wanted) break;
      std::vector<QuadNode> children;
      split(*it, children);
      grew = grew || children.size() > 1;
      for (auto& c : children) nodes.push_back(std::move(c));
      nodes.erase(it);
    }
    if (!grew && static_cast<int>(nodes.size()) < wanted) {
      // Only coincident points left in every node; further splits cannot help.
      bool any = false;
      for (const auto& n : nodes) any = any || (n.members.size() > 1 && n.x1 - n.x0 > 1);
      if (!any) break;
    }
  }
  std::vector<cv::KeyPoint> result;
  result.reserve(nodes.size());
  for (const auto& n : nodes) {
    int best = n.members.front();
    for (int i : n.members)
      if (candidates[i].response > candidates[best].response) best = i;
    result.push_back(candidates[best]);
  }
  // More leaves than wanted (last split overshoots): keep the strongest.
  if (static_cast<int>(result.size()) > wanted) {
    std::stable_sort(result.begin(), result.end(), [](const auto& a, const auto& b) { return a.response > b.response; });
    result.resize(wanted);
  }
  return result;
}

namespace {
std::vector<std::vector<cv::Point>> rotated_patterns(const std::vector<cv::Point>& pattern);
}  // namespace

OrbExtractor::OrbExtractor(const OrbParams& params) : params_(params) {
  if (params.features < 10) throw std::invalid_argument("ORB: features must be >= 10, got " + std::to_string(params.features));
  if (params.levels < 1 || params.levels > 16) throw std::invalid_argument("ORB: levels must be in [1, 16]");
  if (!(params.scale_factor > 1.0 && params.scale_factor < 2.5)) throw std::invalid_argument("ORB: scale_factor must be in (1, 2.5)");
  if (params.ini_fast < 1 || params.min_fast < 1 || params.min_fast > params.ini_fast)
    throw std::invalid_argument("ORB: need 1 <= min_fast <= ini_fast");
  for (int l = 0; l < params.levels; ++l) scale_.push_back(std::pow(params.scale_factor, l));
  // Geometric share per level: level area shrinks by factor^2, keypoints by factor.
  const double f = 1.0 / params.scale_factor;
  double per_level = params.features * (1 - f) / (1 - std::pow(f, params.levels));
  int total = 0;
  for (int l = 0; l < params.levels - 1; ++l) {
    features_per_level_.push_back(static_cast<int>(std::lround(per_level)));
    total += features_per_level_.back();
    per_level *= f;
  }
  features_per_level_.push_back(std::max(0, params.features - total));

  // BRIEF sampling pattern: isotropic Gaussian pairs (sigma = patch/5) clipped to
  // the patch, from a fixed seed so descriptors are the same on every run.
  std::mt19937 rng(0x0b1e5eed);
  std::normal_distribution<double> gauss(0.0, kPatchSize / 5.0);
  auto sample = [&]() { return std::clamp(static_cast<int>(std::lround(gauss(rng))), -13, 13); };
  for (int i = 0; i < 512; ++i) pattern_.emplace_back(sample(), sample());
  // Circle of radius kHalfPatch for the intensity centroid.
  rotated_patterns_ = rotated_patterns(pattern_);
  umax_.resize(kHalfPatch + 1);
  for (int v = 0; v <= kHalfPatch; ++v)
    umax_[v] = static_cast<int>(std::floor(std::sqrt(double(kHalfPatch * kHalfPatch - v * v)) + 0.5));
}

namespace {

float intensity_centroid_angle(const cv::Mat& image, cv::Point2f pt, const std::vector<int>& umax) {
  const int cx = cvRound(pt.x), cy = cvRound(pt.y);
  const int r = static_cast<int>(umax.size()) - 1;
  int m01 = 0, m10 = 0;
  for (int v = -r; v <= r; ++v) {
    const uchar* row = image.ptr<uchar>(cy + v);
    const int u_max = umax[std::abs(v)];
    for (int u = -u_max; u <= u_max; ++u) {
      const int val = row[cx + u];
      m10 += u * val;
      m01 += v * val;
    }
  }
  float angle = cv::fastAtan2(static_cast<float>(m01), static_cast<float>(m10));
  return angle;
}

// The pattern rotated to each of kAngleBins orientations (as in the ORB
// paper's lookup table of steered BRIEF patterns).
constexpr int kAngleBins = 30;
std::vector<std::vector<cv::Point>> rotated_patterns(const std::vector<cv::Point>& pattern) {
  std::vector<std::vector<cv::Point>> out(kAngleBins);
  for (int b = 0; b < kAngleBins; ++b) {
    const double a = 2 * CV_PI * b / kAngleBins, c = std::cos(a), s = std::sin(a);
    for (const cv::Point& p : pattern) out[b].emplace_back(cvRound(p.x * c - p.y * s), cvRound(p.x * s + p.y * c));
  }
  return out;
}

void compute_descriptor(const cv::Mat& blurred, const cv::KeyPoint& kp_level,
                        const std::vector<std::vector<cv::Point>>& patterns, uchar* out) {
  const int bin = static_cast<int>(std::lround(kp_level.angle * kAngleBins / 360.0f)) % kAngleBins;
  const std::vector<cv::Point>& pattern = patterns[bin];
  const uchar* center = blurred.ptr<uchar>(cvRound(kp_level.pt.y)) + cvRound(kp_level.pt.x);
  const int step = static_cast<int>(blurred.step);
  auto value = [&](const cv::Point& p) { return center[p.y * step + p.x]; };
  for (int byte = 0; byte < 32; ++byte) {
    uchar v = 0;
    for (int bit = 0; bit < 8; ++bit) {
      const int k = (byte * 8 + bit) * 2;
      if (value(pattern[k]) < value(pattern[k + 1])) v |= static_cast<uchar>(1 << bit);
    }
    out[byte] = v;
  }
}

}  // namespace

void OrbExtractor::extract(const cv::Mat& gray, std::vector<cv::KeyPoint>& keypoints, cv::Mat& descriptors) const {
  if (gray.empty() || gray.type() != CV_8UC1) throw std::invalid_argument("ORB: the image must be a non-empty 8-bit single-channel image");
  keypoints.clear();
  std::vector<cv::Mat> descs_per_level;
  cv::Mat level_image = gray;
  for (int level = 0; level < params_.levels; ++level) {
    if (level > 0) {
      const cv::Size size(cvRound(gray.cols / scale_[level]), cvRound(gray.rows / scale_[level]));
      if (size.width < 2 * kEdgeThreshold + 8 || size.height < 2 * kEdgeThreshold + 8) break;
      cv::resize(gray, level_image, size, 0, 0, cv::INTER_LINEAR);
    }
    const int min_x = kEdgeThreshold - 3, min_y = kEdgeThreshold - 3;
    const int max_x = level_image.cols - kEdgeThreshold + 3, max_y = level_image.rows - kEdgeThreshold + 3;
    if (max_x - min_x < 16 || max_y - min_y < 16) break;
    // FAST per cell: ini_fast first, min_fast where the cell is too plain.
    constexpr int kCell = 35;
    const int cols = std::max(1, (max_x - min_x) / kCell), rows = std::max(1, (max_y - min_y) / kCell);
    const int cell_w = (max_x - min_x + cols - 1) / cols, cell_h = (max_y - min_y + rows - 1) / rows;
    std::vector<cv::KeyPoint> candidates;
    for (int r = 0; r < rows; ++r) {
      const int y0 = min_y + r * cell_h;
      if (y0 >= max_y - 6) continue;
      const int y1 = std::min(max_y, y0 + cell_h + 6);
      for (int c = 0; c < cols; ++c) {
        const int x0 = min_x + c * cell_w;
        if (x0 >= max_x - 6) continue;
        const int x1 = std::min(max_x, x0 + cell_w + 6);
        const cv::Mat cell = level_image(cv::Range(y0, y1), cv::Range(x0, x1));
        std::vector<cv::KeyPoint> found;
        cv::FAST(cell, found, params_.ini_fast, true);
        if (found.empty()) cv::FAST(cell, found, params_.min_fast, true);
        for (auto& kp : found) {
          kp.pt.x += x0;
          kp.pt.y += y0;
          // Cells overlap by 6 px for FAST's circle; keep each corner once.
          if (kp.pt.x < min_x + c * cell_w || kp.pt.x >= min_x + (c + 1) * cell_w || kp.pt.y < y0 || kp.pt.y >= y0 + cell_h) continue;
          if (kp.pt.x < kEdgeThreshold || kp.pt.y < kEdgeThreshold || kp.pt.x >= level_image.cols - kEdgeThreshold ||
              kp.pt.y >= level_image.rows - kEdgeThreshold)
            continue;
          candidates.push_back(kp);
        }
      }
    }
    std::vector<cv::KeyPoint> kept = quadtree_distribute(candidates, kEdgeThreshold, level_image.cols - kEdgeThreshold,
                                                         kEdgeThreshold, level_image.rows - kEdgeThreshold,
                                                         features_per_level_[level]);
    cv::Mat blurred;
    cv::GaussianBlur(level_image, blurred, cv::Size(7, 7), 2, 2, cv::BORDER_REFLECT_101);
    cv::Mat level_desc(static_cast<int>(kept.size()), 32, CV_8U);
    for (size_t i = 0; i < kept.size(); ++i) {
      cv::KeyPoint& kp = kept[i];
      kp.angle = intensity_centroid_angle(level_image, kp.pt, umax_);
      kp.octave = level;
      kp.size = static_cast<float>(kPatchSize * scale_[level]);
      compute_descriptor(blurred, kp, rotated_patterns_, level_desc.ptr<uchar>(static_cast<int>(i)));
      kp.pt *= static_cast<float>(scale_[level]);
      keypoints.push_back(kp);
    }
    if (!level_desc.empty()) descs_per_level.push_back(level_desc);
  }
  if (descs_per_level.empty()) {
    descriptors = cv::Mat(0, 32, CV_8U);
  } else {
    cv::vconcat(descs_per_level, descriptors);
  }
}

}  // namespace aie::slam
