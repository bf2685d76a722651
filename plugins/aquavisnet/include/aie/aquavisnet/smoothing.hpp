// Temporal stabilisation of the label: the plugin averages the last `window`
// probability vectors the network produced, and only switches the held label
// when another class beats it by at least `hysteresis` in that average. With
// window 1 and hysteresis 0 the label is the raw per-frame argmax.
#pragma once

#include <algorithm>
#include <deque>
#include <stdexcept>

#include "aie/aquavisnet/model.hpp"

namespace aie::aquavisnet {

class LabelSmoother {
 public:
  LabelSmoother(int window, double hysteresis) : window_(window), hysteresis_(hysteresis) {
    if (window < 1) throw std::invalid_argument("smoothing window must be >= 1");
    if (!(hysteresis >= 0.0 && hysteresis <= 1.0)) throw std::invalid_argument("hysteresis must be in [0, 1]");
  }

  // Adds one fresh network output; updates the average and the held label.
  void add(const Probabilities& p) {
    history_.push_back(p);
    if (static_cast<int>(history_.size()) > window_) history_.pop_front();
    mean_.fill(0.0);
    for (const auto& h : history_)
      for (int c = 0; c < kNumClasses; ++c) mean_[c] += h[c] / static_cast<double>(history_.size());
    const int best = static_cast<int>(std::max_element(mean_.begin(), mean_.end()) - mean_.begin());
    if (held_ < 0) {
      held_ = best;
    } else if (best != held_ && mean_[best] > mean_[held_] && mean_[best] - mean_[held_] >= hysteresis_) {
      held_ = best;
    }
  }

  bool empty() const { return held_ < 0; }
  int label() const { return held_; }
  const Probabilities& probabilities() const { return mean_; }

 private:
  int window_;
  double hysteresis_;
  std::deque<Probabilities> history_;
  Probabilities mean_{};
  int held_ = -1;
};

}  // namespace aie::aquavisnet
