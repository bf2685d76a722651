// A snapshot to the payload's messages and back (private to aie_slam_io).
#pragma once

#include <string>

#include "aie/slam/atlas_snapshot.hpp"
#include "map_file.pb.h"

namespace aie::slam::io {

void to_proto(const AtlasSnapshot& atlas, v1::Atlas& out);
// Empty when the messages make a snapshot; else why not (sizes that do not
// agree). References between ids are validate()'s to check.
std::string from_proto(const v1::Atlas& in, AtlasSnapshot& out);

}  // namespace aie::slam::io
