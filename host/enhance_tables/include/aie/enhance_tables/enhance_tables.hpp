// `aie enhance-tables`: the paper's Tables 2 and 3 on real images. Low light:
// original, OpenCV CLAHE (on gray, and per channel), SUB-CLAHE; turbid:
// original, plain DCP (He et al.), DCP-UTI. Means of UCIQE and UIQM over each
// set. The enhancers are the clahe_sub and dcp_uti plugins, loaded like any
// other plugin.
#pragma once

#include <functional>
#include <string>
#include <vector>

#include "aie/host/plugin_registry.hpp"
#include "params.pb.h"

namespace aie::enhance_tables {

// One row of a table: a method's sums over the images it measured.
struct Method {
  std::string name;
  double paper_uciqe, paper_uiqm;  // the paper's Table 2/3 value, NaN if none
  double sum_uciqe = 0, sum_uiqm = 0, sum_brightness = 0;
  int count = 0;
  // Means over the images measured; 0 before any.
  double mean_uciqe() const;
  double mean_uiqm() const;
  double mean_brightness() const;
};

struct Table {
  std::string id;  // "2" or "3", as in the paper
  std::string title, set_description;
  std::vector<Method> methods;  // the original images first
  int images = 0;               // measured by every method
  std::vector<std::string> unreadable;  // image files that could not be read, left out
};

// The folders of the project's shared data folder: low light =
// underwater/OceanDark2/images, turbid = underwater/U45/raw_by_condition/haze
// and underwater/RUIE/UIQS/E.
struct Folders {
  std::vector<std::string> low_light, turbid;
};
Folders shared_data_folders(const std::string& data_root);

// The image files of each folder, at most `limit_per_folder` of each (0: all).
// Throws std::runtime_error naming a folder that is not there.
std::vector<std::string> collect_images(const std::vector<std::string>& folders, int limit_per_folder);

// Called after each image: (images done, images in the set).
using ProgressFn = std::function<void(size_t done, size_t total)>;

// Table 2 over the images of `folders`: the originals, OpenCV's CLAHE with
// `clip` and 8x8 tiles on gray and per B,G,R channel, and clahe_sub with
// `sub_clahe_params`. Throws PluginError when clahe_sub is not found or
// refuses the parameters.
Table low_light_table(const aie::host::PluginRegistry& registry, const std::vector<std::string>& folders,
                      int limit_per_folder, const aie::v1::ParamSet& sub_clahe_params, double clip,
                      const ProgressFn& progress = {});

// Table 3 over the images of `folders`: the originals, plain DCP (dcp_uti with
// plain_dcp_params()) and dcp_uti with `dcp_uti_params`.
Table turbid_table(const aie::host::PluginRegistry& registry, const std::vector<std::string>& folders,
                   int limit_per_folder, const aie::v1::ParamSet& dcp_uti_params, const ProgressFn& progress = {});

// He et al.'s DCP from the dcp_uti plugin: its background light without the
// chromatic check, and no clarity gain.
aie::v1::ParamSet plain_dcp_params();

// The table as printed: title, set, one line per method beside the paper's
// figures, and the last method's change over the originals.
std::string format_table(const Table& table);

// One JSON record per method, one per line.
std::string json_records(const Table& table);

}  // namespace aie::enhance_tables
