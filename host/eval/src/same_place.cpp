#include "aie/eval/same_place.hpp"

#include <algorithm>
#include <cmath>

namespace aie::eval {

double view_share(const Eigen::Isometry3d& T_wa, const Eigen::Isometry3d& T_wb, const ViewCamera& cam,
                  const SceneSurface& surface, int grid) {
  if (cam.fx <= 0 || cam.fy <= 0 || cam.width <= 0 || cam.height <= 0 || grid < 1) return 0;
  const Eigen::Isometry3d T_bw = T_wb.inverse();
  const Eigen::Vector3d c = T_wa.translation();
  const Eigen::Vector3d n = surface.normal.normalized();
  int seen = 0, total = 0;
  for (int i = 0; i < grid; ++i)
    for (int j = 0; j < grid; ++j) {
      // Cell centres, so that the grid covers the image evenly.
      const double u = (i + 0.5) * cam.width / grid, v = (j + 0.5) * cam.height / grid;
      const Eigen::Vector3d d = T_wa.linear() * Eigen::Vector3d((u - cam.cx) / cam.fx, (v - cam.cy) / cam.fy, 1.0).normalized();
      double range = surface.max_range_m;
      const double dn = n.dot(d);
      if (std::abs(dn) > 1e-12) {
        const double t = (surface.offset - n.dot(c)) / dn;
        if (t > 0) range = std::min(range, t);
      }
      const Eigen::Vector3d p = T_bw * (c + range * d);
      ++total;
      if (p.z() <= 1e-9) continue;
      const double ub = cam.fx * p.x() / p.z() + cam.cx, vb = cam.fy * p.y() / p.z() + cam.cy;
      if (ub >= 0 && ub < cam.width && vb >= 0 && vb < cam.height) ++seen;
    }
  return total ? static_cast<double>(seen) / total : 0.0;
}

SamePlace judge_same_place(const Eigen::Isometry3d& T_wa, const Eigen::Isometry3d& T_wb, const ViewCamera& camera,
                           const SceneSurface& surface, const SamePlaceRule& rule) {
  SamePlace s;
  s.centre_distance_m = (T_wa.translation() - T_wb.translation()).norm();
  const double c = T_wa.linear().col(2).normalized().dot(T_wb.linear().col(2).normalized());
  s.axis_angle_deg = std::acos(std::clamp(c, -1.0, 1.0)) * 180.0 / 3.141592653589793;
  s.shared_view = std::max(view_share(T_wa, T_wb, camera, surface), view_share(T_wb, T_wa, camera, surface));
  s.same = s.shared_view >= rule.min_shared_view;
  return s;
}

}  // namespace aie::eval
