// An atlas to plain values and back (aie/slam/atlas_snapshot.hpp): what
// System::export_atlas() and adopt_atlas() are made of.
#pragma once

#include <memory>
#include <string>

#include "aie/slam/atlas_snapshot.hpp"
#include "aie/slam/config.hpp"
#include "aie/slam/data/keyframe_database.hpp"
#include "aie/slam/data/map.hpp"

namespace aie::slam {

// The live keyframes and points of every map with keyframes, each map read
// under its lock; camera, features and vocabulary are the caller's to fill.
AtlasSnapshot snapshot_atlas(const Atlas& atlas) AIE_EXCLUDES(map_data);

// Replaces the atlas's maps by the snapshot's (which must pass validate()):
// keyframes get `camera` and `pyramid`, their undistorted keypoints and grid
// recomputed as tracking computes them, and, with a vocabulary, their words,
// under which `database` indexes them. Returns the keyframes made.
int restore_atlas(const AtlasSnapshot& snapshot, Atlas& atlas, const std::shared_ptr<const CameraGeometry>& camera,
                  const std::shared_ptr<const ScalePyramid>& pyramid, const aie::place::Vocabulary* vocabulary,
                  KeyFrameDatabase* database) AIE_EXCLUDES(map_data);

// Why a system with this camera, configuration and vocabulary cannot adopt
// the snapshot (another image size or intrinsics, another pyramid, another
// or no vocabulary); empty when it can.
std::string incompatibility(const AtlasSnapshot& snapshot, const aie::camera::PinholeCamera& camera,
                            const Config& config, const aie::place::Vocabulary* vocabulary);

// The features of a keyframe as tracking makes them from its keypoints and
// descriptors: undistorted positions and the grid.
std::shared_ptr<const Features> make_features(std::vector<cv::KeyPoint> keypoints, cv::Mat descriptors,
                                              const CameraGeometry& camera);

}  // namespace aie::slam
