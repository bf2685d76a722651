// DCP-UTI (paper section 4.2, equations (3)-(10)): dark-channel-prior
// restoration of turbid underwater images, U = E t + B (1 - t).
#pragma once

#include <opencv2/core.hpp>

namespace aie::dcp_uti {

struct DcpSettings {
  int patch_size = 15;          // side of the patch Omega of the dark channel (pixels)
  double omega = 0.95;          // turbidity limiting parameter of equation (9)
  double t0 = 0.1;              // floor of the transmission in equation (10)
  double bright_fraction = 0.001;  // share of the brightest dark-channel pixels that are B candidates
  bool chromatic_check = true;  // refuse B candidates whose colour is not the water's
  double chroma_tolerance = 0.08;  // allowed L1 distance of a candidate's chromaticity from the water's
  bool refine = true;           // refine t with a guided filter (gray guide)
  int refine_radius = 30;       // guided-filter radius at full resolution (pixels)
  double refine_eps = 1e-3;     // guided-filter regulariser (guide in [0, 1])
  int refine_subsample = 4;     // the guided filter runs on an image this many times smaller
  double clarity = 0.5;         // detail gain after restoration: E + clarity (E - blur(E))
  double clarity_sigma = 1.5;   // Gaussian sigma (pixels) of that blur
};

struct DcpReport {
  cv::Vec3d background;         // B, per channel B, G, R (0-255)
  double mean_transmission = 0;  // mean of max(t, t0) over the image
  int candidates = 0;           // B candidates (brightest dark-channel pixels kept)
  int rejected = 0;             // pool pixels refused by the chromatic check
  bool background_fallback = false;  // every pool pixel was refused: the check was skipped
};

// min over the patch of min over channels (8-bit, uint8 result).
cv::Mat dark_channel(const cv::Mat& bgr, int patch_size);

// Background light B. Pool: the top 5% of the dark channel; water colour: the
// pool's median chromaticity. With the chromatic check, pool pixels whose
// chromaticity is farther than chroma_tolerance (L1) from the water's are
// refused (a white object or a lamp). Candidates: the top bright_fraction of
// the dark channel among the rest; B: the mean colour of the brightest 10% of
// the candidates by B+G+R. Without the check this is He et al.'s rule.
cv::Vec3d estimate_background(const cv::Mat& bgr, const cv::Mat& dark, const DcpSettings& s,
                              DcpReport* report = nullptr);

// The whole chain, keeping its buffers between frames (one per thread):
//   dark channel -> B -> raw t (eq. 9, in 1/255 steps) -> guided-filter
//   refinement on a subsampled grid -> eq. (10) with t in [t0, 1] -> clarity.
// 8-bit BGR in and out (dst may not alias bgr); throws std::invalid_argument
// for another type, an image under 2x2, or settings out of range.
class DcpUtiProcessor {
 public:
  void run(const cv::Mat& bgr, cv::Mat& dst, const DcpSettings& s, DcpReport* report = nullptr);

 private:
  cv::Mat planes_[3], out_planes_[3];
  cv::Mat dark_, min_norm_, dark_norm_, gray_, a_full_, b_full_, restored_, blurred_;
};

// One-shot form of DcpUtiProcessor::run.
void dcp_uti(const cv::Mat& bgr, cv::Mat& dst, const DcpSettings& s, DcpReport* report = nullptr);

}  // namespace aie::dcp_uti
