#pragma once
/// @file
/// Scene files: the environment objects (table, cup, obstacle, ...) as primitives with poses.
///
///   objects:
///     - name: table
///       shape: box            # sphere | box | cylinder | capsule | mesh
///       size: [0.8, 1.4, 0.04]  # box: edge lengths; sphere: radius; cylinder, capsule: radius and length
///       position: [0.75, 0.0, 0.73]
///       rpy: [0, 0, 0]        # optional, URDF convention
///
/// A mesh object gives `file` (relative to the scene file) and an optional `scale`.

#include <string>
#include <vector>

#include "robot/collision_model.hpp"

namespace rhomp::scenario {

/// Throws InputError naming the file, the key path (e.g. objects[2].size) and the value.
std::vector<robot::EnvironmentObject> readSceneFile(const std::string& path);


}  // namespace rhomp::scenario
