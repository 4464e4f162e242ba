#include "firmware/run/outputs.hpp"

#include <sys/stat.h>

#include <algorithm>
#include <cerrno>
#include <cstring>

#include "firmware/output/map_image.hpp"
#include "firmware/output/trajectory_file.hpp"

namespace firmware {

std::vector<core::StampedPose> output_trajectory(const core::MappingController& c) {
  if (c.estimator() != core::Estimator::kRbpfSlam) return {c.trajectory().begin(), c.trajectory().end()};
  const core::Rbpf& slam = c.slam();
  const core::TrajectoryPool& pool = slam.trajectories();
  std::vector<core::StampedPose> updates;  // the best particle's pose at each update, oldest first
  for (core::NodeHandle h = slam.leaf(slam.best_particle()); h != core::kNoNode; h = pool.node(h).parent) {
    updates.push_back({pool.node(h).stamp, pool.node(h).pose});
  }
  std::reverse(updates.begin(), updates.end());
  // Each gated scan after the update it follows, at that update's pose moved by its odometry.
  std::vector<core::StampedPose> path;
  const std::span<const core::GatedScan> gated = slam.gated_scans();
  std::size_t g = 0;
  for (std::size_t k = 0; k < updates.size(); ++k) {
    path.push_back(updates[k]);
    for (; g < gated.size() && gated[g].after_update == k; ++g) {
      const core::Pose2 motion{gated[g].motion_x, gated[g].motion_y, gated[g].motion_theta};
      path.push_back({gated[g].stamp, core::compose(updates[k].pose, motion)});
    }
  }
  return path;
}

std::string make_dir(const std::string& dir) {
  for (std::size_t i = 1; i <= dir.size(); ++i) {
    if (i == dir.size() || dir[i] == '/') {
      const std::string partial = dir.substr(0, i);
      if (mkdir(partial.c_str(), 0755) != 0 && errno != EEXIST) {
        return "cannot create output folder '" + partial + "': " + std::strerror(errno);
      }
    }
  }
  return "";
}

std::string write_outputs(const std::string& dir, const RunFacts& facts, core::TaskTable& tasks,
                          const core::MappingController& controller, const core::Arena& arena) {
  if (std::string err = make_dir(dir); !err.empty()) return err;
  const MapView map = map_view(controller);
  const std::vector<core::StampedPose> path = output_trajectory(controller);
  std::string err;
  if (!write_map_pgm(map, dir, err) || !write_map_png(map, path, dir, err) ||
      !write_trajectory(path, dir + "/trajectory.txt", err) ||
      !write_summary(dir + "/summary.json", facts, tasks, controller, arena, err)) {
    return err;
  }
  return "";
}

}  // namespace firmware
