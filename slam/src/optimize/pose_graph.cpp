#include "aie/slam/optimize/pose_graph.hpp"

#include <ceres/ceres.h>
#include <ceres/rotation.h>

#include <cmath>

#include "aie/slam/optimize/sim3_refinement.hpp"

namespace aie::slam {

namespace {

// E = S_ji * S_iw * S_jw^-1, identity when the edge holds; the residual is
// its angle-axis, translation and log scale (the Sim(3) logarithm to first
// order, with unit information as ORB-SLAM gives its essential-graph edges).
struct Sim3EdgeCost {
  explicit Sim3EdgeCost(const Sim3& S_ji) : S_ji_(S_ji) {}

  template <typename T>
  bool operator()(const T* xi, const T* xj, T* residual) const {
    using M3 = Eigen::Matrix<T, 3, 3>;
    using V3 = Eigen::Matrix<T, 3, 1>;
    M3 Ri, Rj;
    ceres::AngleAxisToRotationMatrix(xi, ceres::ColumnMajorAdapter3x3(Ri.data()));
    ceres::AngleAxisToRotationMatrix(xj, ceres::ColumnMajorAdapter3x3(Rj.data()));
    const V3 ti(xi[3], xi[4], xi[5]), tj(xj[3], xj[4], xj[5]);
    const T si = ceres::exp(xi[6]), sj = ceres::exp(xj[6]);
    // A = S_iw * S_jw^-1
    const M3 RA = Ri * Rj.transpose();
    const V3 tA = ti - (si / sj) * (RA * tj);
    const T log_sA = xi[6] - xj[6];
    const M3 Rm = S_ji_.R.cast<T>();
    const M3 RE = Rm * RA;
    const V3 tE = T(S_ji_.s) * (Rm * tA) + S_ji_.t.cast<T>();
    T aa[3];
    ceres::RotationMatrixToAngleAxis(ceres::ColumnMajorAdapter3x3(RE.data()), aa);
    residual[0] = aa[0];
    residual[1] = aa[1];
    residual[2] = aa[2];
    residual[3] = tE(0);
    residual[4] = tE(1);
    residual[5] = tE(2);
    residual[6] = T(std::log(S_ji_.s)) + log_sA;
    return true;
  }

  Sim3 S_ji_;
};

}  // namespace

EdgeError edge_error(const PoseGraph& graph, const PoseGraph::Edge& edge) {
  const Sim3 E = edge.S_ji * graph.vertices[edge.i].S_cw * graph.vertices[edge.j].S_cw.inverse();
  EdgeError e;
  e.rotation = Eigen::AngleAxisd(E.R).angle();
  e.translation = E.t.norm();
  e.log_scale = std::abs(std::log(E.s));
  return e;
}

bool optimize_pose_graph(PoseGraph& graph, int iterations) {
  std::vector<double> x(7 * graph.vertices.size());
  for (size_t v = 0; v < graph.vertices.size(); ++v) sim3_to_params(graph.vertices[v].S_cw, &x[7 * v]);
  ceres::Problem problem;
  for (const PoseGraph::Edge& e : graph.edges) {
    if (e.i == e.j) continue;
    problem.AddResidualBlock(new ceres::AutoDiffCostFunction<Sim3EdgeCost, 7, 7, 7>(new Sim3EdgeCost(e.S_ji)), nullptr,
                             &x[7 * e.i], &x[7 * e.j]);
  }
  for (size_t v = 0; v < graph.vertices.size(); ++v)
    if (graph.vertices[v].fixed && problem.HasParameterBlock(&x[7 * v])) problem.SetParameterBlockConstant(&x[7 * v]);
  if (problem.NumResidualBlocks() == 0) return true;
  ceres::Solver::Options options;
  options.linear_solver_type = ceres::SPARSE_NORMAL_CHOLESKY;
  // Eigen's sparse Cholesky where Ceres has it: SuiteSparse's runs OpenMP
  // threads of its own, which ThreadSanitizer cannot follow (it reported them
  // racing with the loop thread) and which the shared machine does not need.
  if (ceres::IsSparseLinearAlgebraLibraryTypeAvailable(ceres::EIGEN_SPARSE))
    options.sparse_linear_algebra_library_type = ceres::EIGEN_SPARSE;
  options.max_num_iterations = iterations;
  options.num_threads = 1;
  options.logging_type = ceres::SILENT;
  ceres::Solver::Summary summary;
  ceres::Solve(options, &problem, &summary);
  if (summary.termination_type == ceres::FAILURE) return false;
  for (size_t v = 0; v < graph.vertices.size(); ++v)
    if (!graph.vertices[v].fixed) graph.vertices[v].S_cw = params_to_sim3(&x[7 * v]);
  return true;
}

}  // namespace aie::slam
