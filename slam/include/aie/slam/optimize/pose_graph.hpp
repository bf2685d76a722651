// Pose-graph optimisation over Sim(3) (the essential graph of loop closing):
// vertices are world->camera similarities, edges relative similarities
// measured before the loop's correction. Loop closing builds the graph from a
// map; the graph itself knows nothing of keyframes, so it is tested alone.
#pragma once

#include <vector>

#include "aie/slam/geometry/sim3.hpp"

namespace aie::slam {

struct PoseGraph {
  struct Vertex {
    Sim3 S_cw;
    bool fixed = false;
  };
  // S_ji maps camera i's frame into camera j's: S_jw = S_ji * S_iw when the
  // edge holds exactly.
  struct Edge {
    int i = 0, j = 0;
    Sim3 S_ji;
  };
  std::vector<Vertex> vertices;
  std::vector<Edge> edges;
};

// The residual of an edge with its vertices' current values: the angle of
// the rotation error, the norm of the translation error and |log| of the scale error.
struct EdgeError {
  double rotation = 0, translation = 0, log_scale = 0;
};
EdgeError edge_error(const PoseGraph& graph, const PoseGraph::Edge& edge);

// Levenberg-Marquardt over every vertex not fixed (at least one must be, the
// gauge), single-threaded so that a run is deterministic. Returns false when
// Ceres reports a failure (the vertices then keep their values).
bool optimize_pose_graph(PoseGraph& graph, int iterations = 20);

}  // namespace aie::slam
