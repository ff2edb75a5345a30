#include <gtest/gtest.h>

#include "common/input_error.hpp"
#include "scenario/scene_file.hpp"
#include "test_support.hpp"

using rhomp::scenario::readSceneFile;

namespace {

std::string sceneError(const std::string& yaml) {
  const rhomp::test::TempFile file("scene.yaml", yaml);
  try {
    readSceneFile(file.path());
  } catch (const rhomp::InputError& error) {
    return error.what();
  }
  return "";
}

}  // namespace

TEST(SceneFile, ReadsTheCandyScene) {
  const auto objects = readSceneFile(rhomp::test::candyScene());
  ASSERT_EQ(objects.size(), 3u);
  EXPECT_EQ(objects[0].name, "table");
  EXPECT_EQ(objects[1].name, "cup");
  EXPECT_EQ(objects[1].shape.kind, rhomp::robot::Shape::Kind::Cylinder);
  EXPECT_TRUE(objects[1].pose.translation().isApprox(Eigen::Vector3d(0.48, -0.30, 0.75)));
}

TEST(SceneFile, RotationFollowsUrdfRpy) {
  const rhomp::test::TempFile file(
      "scene.yaml", "objects:\n  - {name: bar, shape: capsule, radius: 0.1, length: 1, position: [0, 0, 1], rpy: [0, 0, 1.5707963267948966]}\n");
  const auto objects = readSceneFile(file.path());
  EXPECT_TRUE((objects[0].pose.linear() * Eigen::Vector3d::UnitX()).isApprox(Eigen::Vector3d::UnitY(), 1e-12));
}

TEST(SceneFile, MissingFileIsNamed) {
  try {
    readSceneFile("/nonexistent/scene.yaml");
    FAIL();
  } catch (const rhomp::InputError& error) {
    EXPECT_NE(std::string(error.what()).find("/nonexistent/scene.yaml: scene file not found"), std::string::npos);
  }
}

TEST(SceneFile, ErrorsNameFileKeyAndValue) {
  auto expectError = [](const std::string& yaml, const std::string& expected) {
    const std::string message = sceneError(yaml);
    EXPECT_NE(message.find("scene.yaml"), std::string::npos) << message;
    EXPECT_NE(message.find(expected), std::string::npos) << "expected '" << expected << "' in: " << message;
  };
  expectError("objects: [\n", "malformed YAML");
  expectError("things: []\n", "things: unknown key");
  // A key that is a sequence (found by fuzzing: it escaped as yaml-cpp's bad conversion).
  expectError("objects:\n  - name: t\n    ? [1, 2]\n    : box\n", "objects[0]: a key must be a plain name, got '[1, 2]'");
  expectError("objects: 3\n", "objects: expected a list of objects");
  expectError("- 1\n- 2\n", "(top level): expected a map");
  expectError("", "(top level): expected a map");
  expectError("objects:\n  - {name: t, shape: box, size: [1, 2], position: [0, 0, 0]}\n",
              "objects[0].size: expected a list of 3 numbers, got '[1, 2]'");
  expectError("objects:\n  - {name: t, shape: box, size: [1, -2, 1], position: [0, 0, 0]}\n",
              "objects[0].size[1]: expected a positive number, got '-2'");
  expectError("objects:\n  - {name: t, shape: torus, position: [0, 0, 0]}\n",
              "objects[0].shape: expected sphere, box, cylinder, capsule or mesh, got 'torus'");
  expectError("objects:\n  - {name: t, shape: sphere, radius: .nan, position: [0, 0, 0]}\n",
              "objects[0].radius: expected a finite number");
  expectError("objects:\n  - {name: t, shape: sphere, radius: 1, position: [0, 0, 0]}\n"
              "  - {name: t, shape: sphere, radius: 1, position: [0, 0, 0]}\n",
              "objects[1].name: 't' is defined twice");
  expectError("objects:\n  - {name: t, shape: sphere, radius: 1}\n", "objects[0].position: expected a list of 3 numbers");
  expectError("objects:\n  - {name: t, shape: sphere, radius: 1, position: [0, 0, 0], rotation: [0, 0, 1]}\n",
              "objects[0].rotation: unknown key");
  expectError("objects: []\nobstacles: []\n", "obstacles: unknown key");
}
